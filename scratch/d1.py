import numpy as np, kdtransfer as kd
from kdtransfer.control.types import ContactPhase
scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=15)
res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
d = res.phase_mask(ContactPhase.DRAW)
print(res.true_surface.normal, res.surface.normal)
print(res.tip_rot[d][100])
z = res.tip_rot[d][:, :, 2]
print(z[::500])
print(res.tip_surface[d][::300])
print(res.measured_tangential[d][::300])
