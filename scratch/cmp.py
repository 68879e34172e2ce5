import sys, warnings, dataclasses, json
warnings.simplefilter("ignore")
import kdtransfer as kd
from kdtransfer.control.surface_law import SurfaceEstimateSettings
from kdtransfer.control.hybrid import HybridForcePositionController
rows = json.loads(sys.argv[1]); opts = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
for kw in rows:
    at = kw.pop("approach_timeout", None)
    scn = kd.sim.Scenario.line_drawing(**kw)
    if at: scn = dataclasses.replace(scn, approach_timeout=at)
    robot = kd.robot.kinova_gen2()
    out = []
    for name, st in (("off", SurfaceEstimateSettings(enabled=False)), ("on", SurfaceEstimateSettings(**opts))):
        c = HybridForcePositionController(robot, dt=1.0 / scn.controller_rate, surface=robot.default_surface(), surface_estimate=st)
        m = kd.sim.simulate(scn, controller=c, seed=0, raise_on_warning=False).metrics
        out.append(f"{name}: drawn {m['draw_completion']:.3f} F {100*m['force_rel_rmse']:.2f}% path {1e3*m['path_rmse']:.2f}/{1e3*m['path_max']:.2f} ov {100*m['overshoot']:.1f}% loss {m['contact_losses']} v {m['velocity_violations']}")
    print(kw, " | ".join(out), flush=True)
