import numpy as np, kdtransfer as kd, warnings, sys, dataclasses
warnings.simplefilter("ignore")
from kdtransfer.control.types import ContactPhase
tilt = float(sys.argv[1]); rate = float(sys.argv[2]) if len(sys.argv) > 2 else 1000.0
scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt, controller_rate=rate)
scn = dataclasses.replace(scn, approach_timeout=6.0)
res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
m = res.metrics
print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in m.items() if k in ("draw_completion","force_rel_rmse","path_rmse","path_max","draw_path_rmse","contact_losses","velocity_violations","torque_violations","overshoot")})
d = res.phase_mask(ContactPhase.DRAW)
ts = res.tip_true_surface
