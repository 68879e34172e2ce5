import numpy as np, kdtransfer as kd, sys
from kdtransfer.control.types import ContactPhase
for tilt in [0, 5, 15, -15]:
    scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt)
    res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
    d = res.phase_mask(ContactPhase.DRAW)
    z = res.tip_rot[d][:, :, 2]
    ang = np.degrees(np.arcsin(np.clip(z[:,0], -1, 1)))
    print(tilt, "axis x-tilt deg along stroke", np.round(ang[::400],1), "flags", np.unique(res.flags[d]), {k: v for k, v in res.metrics.items() if 'viol' in k})
