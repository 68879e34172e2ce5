import sys, json, functools
import numpy as np
import kdtransfer.sim.off_nominal as on
from kdtransfer.sim.invariants import check_episode
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.surface_law import SurfaceEstimateSettings
fam, seed = sys.argv[1], int(sys.argv[2]); opts = json.loads(sys.argv[3]) if len(sys.argv) > 3 else {}
slopes = []
class C(HybridForcePositionController):
    def __init__(self, *a, **k):
        super().__init__(*a, surface_estimate=SurfaceEstimateSettings(**opts), **k)
    def step(self, s, sp):
        o = super().step(s, sp); slopes.append((round(s.t,3), *np.round(o.info["surface_slope"],3), o.info["phase"].value, *np.round(1e3*np.array(o.info["tip"]),2), round(s.force,2), *(np.round(s.tangential,2) if s.tangential is not None else ()))); return o
on.HybridForcePositionController = C
robot = on.default_robot()
ep = on.episode(fam, seed)
rep = check_episode(on.run_episode(ep, robot), robot.limits, ep.label)
print(opts, rep.ok, rep.summary()[:300])
s = np.array([x[:3] for x in slopes], dtype=float)
print("max |g|", np.abs(s[:, 1:]).max(axis=0))
for x in slopes[::max(1, len(slopes)//15)]: print(x)
