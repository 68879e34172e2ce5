"""Drive kdtransfer's hybrid force/position controller with your own plant.

The plant here is a rigid-contact integration on Pinocchio (no MuJoCo): the pen tip touches the
plane of a :class:`kd.control.SurfaceFrame`; while it presses, the unilateral normal constraint

    J_n q̈ + (J̇ v)_n = −K_b h − D_b ḣ            (h: tip height above the plane, Baumgarte)

is solved with the dynamics M q̈ + h(q, v) = τ + J_nᵀ λ + J_tᵀ f_t in one KKT system for (q̈, λ);
the contact releases when λ would be negative. Coulomb friction f_t = −μ λ v_t / max(‖v_t‖, v_ε)
acts in the plane (v_ε regularises it at rest). Semi-implicit Euler: v ← v + q̈ dt, q ← q + v dt.

The rules a loop of your own must follow (the package's MuJoCo runner follows them too):

1. **Start with the pen perpendicular** to the surface, at rest a little above it:
   ``kd.control.start_posture(robot, surface, xy=first_point, height=...)``.
2. **Hold the reference clock until DRAW**: give the reference's first contact sample while
   ``ctrl.phase`` is APPROACH or RAMP_UP, and let the reference time run from the tick the
   controller reports DRAW. Stamp every setpoint with the *current* time (``Setpoint.t``), not
   the held reference time, or the controller flags the reference as stale.
3. **Force feedback in the controller's surface frame**: ``RobotState.force`` is the normal
   force the surface exerts on the pen along n̂ (≥ 0), ``tangential`` its in-plane x, y part.
4. **Your own dynamics need their own** ``pin.Data``: the controller calls
   ``pin.computeAllTerms`` on ``robot.data`` every tick, so a plant that also used it would read
   the controller's numbers (and overwrite them).

Usage:
    python examples/own_loop.py                      # Kinova Gen2, 12 cm line at 5 N
    python examples/own_loop.py --robot panda --force 8 --whiteboard
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

import kdtransfer as kd
from kdtransfer.control import ContactPhase, RobotState, Setpoint, SurfaceFrame

DT = 1e-3  # s, plant step and controller period
K_B, D_B = 400.0, 40.0  # 1/s², 1/s: Baumgarte gains of the contact constraint
FRICTION = 0.3  # Coulomb coefficient pen on paper
V_EPS = 5e-3  # m/s, friction regularisation speed
START_HEIGHT = 0.015  # m above the surface at the start
ROBOTS = {"gen2": kd.robot.kinova_gen2, "ur5": kd.robot.ur5, "panda": kd.robot.panda}


class PenOnPlane:
    """Rigid-contact plant of an arm whose tool tip draws on a plane (see the module docstring).

    It keeps its own ``pin.Data`` (rule 4).
    """

    def __init__(self, robot: kd.robot.RobotModel, surface: SurfaceFrame, q0: np.ndarray):
        self.model = robot.model
        self.data = robot.model.createData()  # NOT robot.data: the controller uses that one
        self.tip = robot.tip_frame_id
        self.surface = surface
        self.q = np.array(q0, dtype=float)
        self.v = np.zeros(robot.nv)
        self.normal_force = 0.0  # λ of the last step, N
        self.tangential = np.zeros(2)  # friction on the pen in surface x, y, N

    def tip_in_surface(self) -> np.ndarray:
        """Tip position in the surface frame (x, y, height), m."""
        pin.framesForwardKinematics(self.model, self.data, self.q)
        return self.surface.to_surface(self.data.oMf[self.tip].translation)

    def step(self, tau: np.ndarray) -> None:
        model, data, q, v = self.model, self.data, self.q, self.v
        pin.computeAllTerms(model, data, q, v)
        pose = pin.updateFramePlacement(model, data, self.tip)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        rt = self.surface.rotation.T
        jac = rt @ pin.getFrameJacobian(model, data, self.tip, lwa)[:3]  # rows x, y, n
        drift = rt @ pin.getFrameClassicalAcceleration(model, data, self.tip, lwa).linear
        mass = np.triu(data.M) + np.triu(data.M, 1).T
        height = float(self.surface.to_surface(pose.translation)[2])
        tip_vel = jac @ v
        v_t = tip_vel[:2]
        f_t = -FRICTION * self.normal_force * v_t / max(float(np.linalg.norm(v_t)), V_EPS)
        rhs = tau - data.nle + jac[:2].T @ f_t
        qdd, lam = np.linalg.solve(mass, rhs), 0.0
        if height <= 0.0:
            nv = model.nv
            kkt = np.zeros((nv + 1, nv + 1))
            kkt[:nv, :nv] = mass
            kkt[:nv, nv] = -jac[2]
            kkt[nv, :nv] = jac[2]
            b = np.append(rhs, -drift[2] - K_B * height - D_B * tip_vel[2])
            sol = np.linalg.solve(kkt, b)
            if sol[nv] > 0.0:
                qdd, lam = sol[:nv], float(sol[nv])
        self.normal_force = lam
        self.tangential = f_t if lam > 0.0 else np.zeros(2)
        self.v = v + DT * qdd
        self.q = q + DT * self.v


def run(
    robot: kd.robot.RobotModel,
    surface: SurfaceFrame,
    force: float = 5.0,
    length: float = 0.12,
    duration: float = 3.0,
    t_max: float = 8.0,
) -> dict[str, float]:
    """Draw a min-jerk line along surface x; returns force and path errors while drawing."""
    ref = kd.sim.line_reference(force=force, length=length, duration=duration)
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT, surface=surface)
    q0 = kd.control.start_posture(robot, surface, xy=ref.p[0], height=START_HEIGHT)  # rule 1
    plant = PenOnPlane(robot, surface, q0)
    ref_clock = ref.t0  # held at the first sample until DRAW (rule 2)
    drawing = False
    f_err, p_err, statuses = [], [], set()
    for k in range(round(t_max / DT)):
        t = k * DT
        if ctrl.phase is ContactPhase.DRAW:
            drawing = True
        if drawing:
            ref_clock += DT
        sp = ref.sample(min(ref_clock, ref.t1))
        sp = Setpoint(p=sp.p, v=sp.v, a=sp.a, force=sp.force if ref_clock < ref.t1 else 0.0, t=t)
        state = RobotState(  # rule 3: the force on the pen, in the controller's surface frame
            q=plant.q.copy(), v=plant.v.copy(), force=plant.normal_force,
            tangential=plant.tangential.copy(), t=t,
        )  # fmt: skip
        out = ctrl.step(state, sp)
        statuses.add(out.status)
        plant.step(out.tau)
        if drawing and ref_clock < ref.t1 and ctrl.phase is ContactPhase.DRAW:
            f_err.append(plant.normal_force - sp.force)
            p_err.append(np.linalg.norm(plant.tip_in_surface()[:2] - sp.p))
        if ref_clock >= ref.t1 and plant.tip_in_surface()[2] > START_HEIGHT / 2:
            break  # lifted off after the stroke
    f_rms = float(np.sqrt(np.mean(np.square(f_err)))) if f_err else float("nan")
    return {
        "draw_ticks": float(len(f_err)),
        "force_rmse": f_rms,
        "force_rel_rmse": f_rms / force,
        "path_rmse": float(np.sqrt(np.mean(np.square(p_err)))) if p_err else float("nan"),
        "all_ok": float(statuses == {kd.control.ControllerStatus.OK}),
        "lifted": float(plant.tip_in_surface()[2] > START_HEIGHT / 2 and ref_clock >= ref.t1),
    }


def main(argv: Sequence[str] | None = None) -> dict[str, float]:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--robot", choices=sorted(ROBOTS), default="gen2")
    p.add_argument("--force", type=float, default=5.0, help="N")
    p.add_argument("--length", type=float, default=0.12, help="m, line length")
    p.add_argument("--duration", type=float, default=3.0, help="s, stroke duration")
    p.add_argument("--whiteboard", action="store_true", help="a vertical board facing the arm")
    args = p.parse_args(argv)
    robot = ROBOTS[args.robot]()
    surface = robot.default_surface()
    if args.whiteboard:  # 55 cm ahead, its centre 45 cm above the base, facing the arm
        origin = np.array([0.55, surface.origin[1], 0.45])
        surface = SurfaceFrame.from_normal(origin, (-1.0, 0.0, 0.0))
    res = run(robot, surface, force=args.force, length=args.length, duration=args.duration)
    print(
        f"{robot.name}: {res['draw_ticks']:.0f} ticks drawing, "
        f"force RMSE {res['force_rmse']:.3f} N ({100 * res['force_rel_rmse']:.1f} %), "
        f"path RMSE {1e3 * res['path_rmse']:.3f} mm, "
        f"all ticks OK: {bool(res['all_ok'])}, lifted: {bool(res['lifted'])}"
    )
    return res


if __name__ == "__main__":
    main()
