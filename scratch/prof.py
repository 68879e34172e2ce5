import sys, warnings, json, dataclasses
warnings.simplefilter("ignore")
import numpy as np, kdtransfer as kd
from kdtransfer.control.surface_law import SurfaceEstimateSettings
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.types import ContactPhase
kw = json.loads(sys.argv[1]); opts = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
scn = kd.sim.Scenario.line_drawing(**kw)
robot = kd.robot.kinova_gen2()
c = HybridForcePositionController(robot, dt=1.0 / scn.controller_rate, surface=robot.default_surface(), surface_estimate=SurfaceEstimateSettings(**opts))
rec = {}
step = c.step
def st(s, sp):
    o = step(s, sp); rec[round(s.t, 6)] = o.info.get("surface_slope", (np.nan, np.nan))
    return o
c.step = st
res = kd.sim.simulate(scn, controller=c, seed=0, raise_on_warning=False)
d = res.phase_mask(ContactPhase.DRAW)
idx = np.flatnonzero(d)
F = res.contact_force; ref = res.setpoint_force; ts = res.tip_true_surface
print(res.metrics["force_rel_rmse"], res.metrics["path_rmse"])
for chunk in np.array_split(idx, 15):
    k = chunk[len(chunk)//2]
    g = rec.get(round(res.t[k], 6), (np.nan, np.nan))
    print(f"t {res.t[k]:.2f} x {1e3*ts[k,0]:6.1f} refx {1e3*res.setpoint_p[k,0]:6.1f} Ferr {np.sqrt(np.mean((F[chunk]-ref[chunk])**2)):.3f} mean {np.mean(F[chunk]-ref[chunk]):+.3f} gx {g[0]:+.4f} pathx {1e3*np.sqrt(np.mean((ts[chunk,0]-res.setpoint_p[chunk,0])**2)):.2f} pathy {1e3*np.sqrt(np.mean((ts[chunk,1]-res.setpoint_p[chunk,1])**2)):.2f} gy {g[1]:+.4f}")
