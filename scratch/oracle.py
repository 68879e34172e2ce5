"""Oracle experiment: which of the three corrections removes the 15° error."""
import os, sys, math
import numpy as np, casadi as ca
import kdtransfer as kd
from kdtransfer.control.types import ContactPhase
from kdtransfer.control.tasks import normal_motion, pen_axis
from kdtransfer.sim import runner

tilt = float(sys.argv[1]); opts = sys.argv[2] if len(sys.argv) > 2 else ""
th = math.radians(tilt)
slope = -math.tan(th)
n_true = np.array([math.sin(th), 0.0, math.cos(th)])  # told frame == world rot for the mat? check
if "v" in opts:
    orig = normal_motion.NormalMotionTask.expressions
    def expr(self, s, p):
        z, zd = s.p_s[2], s.v_s[2]
        ff = slope * s.v_s[0]
        velocity = p["kv"] * (p["zdot_ref"] - zd)
        position = p["kp"] * (p["z_ref"] - z) + p["kd"] * (p["zdot_ref"] - zd)
        damping = p["a_bias"] - p["kc"] * (zd - ff)
        a = ca.if_else(p["position"] > 0.5, position, ca.if_else(p["velocity"] > 0.5, velocity, damping))
        return ca.horzcat(s.normal.T, ca.SX.zeros(1, 3)), a
    normal_motion.NormalMotionTask.expressions = expr
if "a" in opts:
    def err(self, s, p):
        n = ca.mtimes(s.R_s, ca.DM(n_true))
        return ca.cross(s.R[:, 2], -n)
    pen_axis.PenAxisTask.error_expression = err
orig_dc = runner.default_controller
def dc(robot, rate, surface):
    c = orig_dc(robot, rate, surface)
    if "f" in opts:
        step = c.step
        def st(state, sp):
            if state.tangential is not None:
                f = np.array([state.tangential[0], state.tangential[1], state.force])
                state.force = float(f @ n_true)
            return step(state, sp)
        c.step = st
    return c
runner.default_controller = dc
rate = float(os.environ.get("RATE", 1000))
scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt, controller_rate=rate)
res = kd.sim.simulate(scn, seed=0, raise_on_warning=False)
m = res.metrics
d = res.phase_mask(ContactPhase.DRAW)
z = res.tip_rot[d][:, :, 2]
print(f"tilt {tilt} opts '{opts}': drawn {m['draw_completion']:.3f} rel {100*m['force_rel_rmse']:.2f}% path {1e3*m['path_rmse']:.2f}mm losses {m['contact_losses']} vviol {m['velocity_violations']} axis x-deg {np.round(np.degrees(np.arcsin(z[::600,0])),1)}")
