import warnings, sys
import kdtransfer as kd
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.surface_law import SurfaceEstimateSettings
rate = float(sys.argv[1]) if len(sys.argv) > 1 else 1000.0
for en in (True, False):
    robot = kd.robot.kinova_gen2()
    c = HybridForcePositionController(robot, dt=1/rate, surface=robot.default_surface(), force_cap=40.0, surface_estimate=SurfaceEstimateSettings(enabled=en))
    scn = kd.sim.Scenario.line_drawing(force=30.0, controller_rate=rate)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        m = kd.sim.simulate(scn, controller=c, seed=0, raise_on_warning=False).metrics
    print(rate, "estimate" if en else "told", {k: round(m[k], 4) for k in ("draw_completion", "force_rel_rmse", "path_rmse", "overshoot", "peak_force")}, m["contact_losses"], m["torque_violations"], m["velocity_violations"], [str(x.message)[:80] for x in w])
