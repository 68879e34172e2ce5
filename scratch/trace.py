import sys, warnings, json, dataclasses
warnings.simplefilter("ignore")
import numpy as np, kdtransfer as kd
from kdtransfer.control.surface_law import SurfaceEstimateSettings
from kdtransfer.control.hybrid import HybridForcePositionController
kw = json.loads(sys.argv[1]); opts = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
scn = kd.sim.Scenario.line_drawing(**kw)
robot = kd.robot.kinova_gen2()
c = HybridForcePositionController(robot, dt=1.0 / scn.controller_rate, surface=robot.default_surface(), surface_estimate=SurfaceEstimateSettings(**opts))
rec = []
step = c.step
def st(s, sp):
    o = step(s, sp); rec.append((s.t, o.info["phase"].value if o.info["phase"] else "", *o.info.get("surface_slope", (np.nan, np.nan)), o.info["tip"][0]))
    return o
c.step = st
res = kd.sim.simulate(scn, controller=c, seed=0, raise_on_warning=False)
every = max(1, len(rec) // 40)
for r in rec[::every]:
    print(f"{r[0]:.3f} {r[1]:9s} gx {r[2]:+.4f} gy {r[3]:+.4f} x {1e3*r[4]:.1f}")
