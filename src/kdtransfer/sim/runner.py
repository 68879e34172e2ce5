"""``simulate``: the closed loop of controller, MuJoCo arm, pen, surface, sensors and mat.

Timing. Physics step dt = 1 ms (implicitfast). The controller runs every ``hold_steps`` physics
steps (1 at 1 kHz; 10 at 100 Hz, its torque held in between). One physics tick i, at t_i = i·dt:

1. faults due on the stroke clock are applied to the model;
2. on a controller tick: the force source's reading (at least one step old), the setpoint from
   the reference clock, ``controller.step(state, setpoint)``, the command to the motors;
3. the physics step: kinematics, collisions and constraint forces at t_i under that command,
   then integration to t_{i+1} — one ``mj_step``, or ``mj_step1`` before 2 and ``mj_step2``
   after it when the force source needs MuJoCo's kinematics at t_i when it is read (the
   joint-torque estimate's Jacobian); for this integrator both give the same numbers. MuJoCo
   warnings are checked after every 10th step and at the end;
4. the true pen/surface force at t_i, the sensors' records and, at the mat's rate, a mat frame.

The reference clock is held at the first contact sample while the controller is in APPROACH or
RAMP_UP; it runs from the tick the controller reports DRAW (the stroke start). After the
reference ends the setpoint force is 0 and the run stops once the controller is in LIFT with the
tip ``lift_clearance`` above the real surface, or ``settle_time`` later at the latest. If the
stroke has not started after ``approach_timeout`` s the run stops there.

The loop itself is :class:`kdtransfer.sim.loop.ClosedLoop`; it reuses one RobotState and one
Setpoint every tick, whose arrays are read-only views (of MjData's state, of the reference
table of :func:`reference_grid`): a controller must copy what it wants to keep.
"""

from __future__ import annotations

import math
import time
import warnings
from functools import cache
from typing import Any

import numpy as np

from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import ParameterError, UnsupportedScenarioError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.controller import command_kind
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel
from kdtransfer.sim.command import make_command
from kdtransfer.sim.engine import SimEngine, check_engine
from kdtransfer.sim.loop import ClosedLoop
from kdtransfer.sim.metrics import StrokeNotStartedWarning, compute_metrics, stroke_failure
from kdtransfer.sim.mujoco_engine import MuJoCoEngine
from kdtransfer.sim.result import TickLog, TrialResult
from kdtransfer.sim.scenario import Scenario
from kdtransfer.sim.scene import build_scene
from kdtransfer.sim.sensors import make_source
from kdtransfer.sim.surfaces import SurfaceShape
from kdtransfer.tracking.reference import Reference


@cache
def default_robot() -> RobotModel:
    """The Kinova Gen2 with its default pen (built once per process)."""
    from kdtransfer.robot import kinova_gen2

    return kinova_gen2()


def default_controller(robot: RobotModel, rate_hz: float, surface: SurfaceFrame) -> Any:
    """The hybrid force/position controller at ``rate_hz``, told only the nominal surface."""
    from kdtransfer.control.hybrid.controller import HybridForcePositionController

    return HybridForcePositionController(robot, dt=1.0 / rate_hz, surface=surface)


def simulate(
    scenario: Scenario,
    controller: Any = None,
    seed: int = 0,
    progress: bool = False,
    raise_on_warning: bool = True,
    robot: RobotModel | None = None,
    command: str = "torque",
    video: Any = None,
    engine: str = "mujoco",
    contact: Any = None,
) -> TrialResult:
    """Run one scenario in closed loop and score it.

    Args:
        scenario: what to draw, perturbations and faults.
        controller: anything with ``step(RobotState, Setpoint) -> ControlOutput`` (and
            optionally ``phase``, ``reset()``, ``dt``). None: a fresh
            ``HybridForcePositionController`` at the scenario's rate with the nominal surface.
            A given controller is ``reset()`` first; its ``dt`` must equal the control period.
        seed: seeds every noise source; equal seeds give bit-identical runs.
        progress: show a tqdm progress bar.
        raise_on_warning: raise :class:`SimulationError` at the first MuJoCo warning (else
            record it in ``result.warnings`` and carry on).
        robot: the arm, simulated and given to the default controller (default: the
            scenario's ``robot``, else ``kinova_gen2()``; see :func:`resolve_robot` for what
            must agree with a given controller).
        command: how the output reaches the motors (see :mod:`kdtransfer.sim.command`). A
            controller with the attribute ``command = "velocity"`` (``AdmittanceController``)
            is always run through the 1 kHz joint-velocity servo of
            :mod:`kdtransfer.sim.velocity_servo`, which servoes ``ControlOutput.qdot``.
        video: a ``.mp4``/``.gif`` path or a :class:`~kdtransfer.sim.video.VideoSpec`: render
            the run offscreen into that file (:mod:`kdtransfer.sim.video`; needs the
            ``video`` extra and an OpenGL backend, else ``RenderError``). The simulation is
            unchanged; the rendering time is not counted in ``wall_time``. MuJoCo only
            (the recorder renders the MuJoCo engine's model and data).
        engine: the physics engine, ``"mujoco"`` (default) or ``"drake"`` (needs the ``drake``
            extra; see :mod:`kdtransfer.sim.drake`). A scenario field the engine cannot honour
            raises :class:`~kdtransfer.exceptions.UnsupportedScenarioError`.
        contact: Drake only: a :class:`kdtransfer.sim.drake.DrakeContact` (contact model and
            its parameters; None = its defaults). Must be None for MuJoCo, whose contact is the
            scenario's ``surface_stiffness`` / ``surface_solimp``.

    Returns:
        a :class:`TrialResult` with per-tick logs and ``metrics``.
    """
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"simulate needs a Scenario, got {type(scenario).__name__}")
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    engine = check_engine(engine)
    if video is not None and engine != "mujoco":
        raise UnsupportedScenarioError(
            f"video={video!r} is not supported by engine={engine!r} (the recorder renders the "
            "MuJoCo engine's model and data); expected None"
        )
    recorder = None
    if video is not None:
        from kdtransfer.sim.video import VideoRecorder, as_video_spec

        recorder = VideoRecorder(as_video_spec(video))
    robot = resolve_robot(scenario, controller, robot)
    nominal = robot.default_surface() if scenario.surface is None else scenario.surface
    shape = scenario.true_shape(nominal)
    eng = make_engine(scenario, engine, contact, robot=robot, nominal=nominal, shape=shape)
    dt = eng.dt
    hold = scenario.hold_steps
    ctrl_dt = hold * dt
    if controller is None:
        controller = default_controller(robot, scenario.controller_rate, nominal)
    else:
        cdt = getattr(controller, "dt", None)
        if cdt is not None and abs(float(cdt) - ctrl_dt) > 1e-12:
            raise ParameterError(
                f"controller.dt = {cdt} s but the scenario runs it every {ctrl_dt} s "
                f"(controller_rate {scenario.controller_rate} Hz)"
            )
        if hasattr(controller, "reset"):
            controller.reset()
    ref = scenario.resolved_reference()
    positive = np.flatnonzero(ref.force > 0.0)
    k0 = int(positive[0]) if positive.size else 0
    t_hold = float(ref.t[k0])
    if scenario.start_q is None:
        height = scenario.start_height_above_told(nominal)
        q0 = start_posture(robot, nominal, xy=ref.p[k0], height=height)
    elif len(scenario.start_q) != eng.nv:
        raise ParameterError(f"Scenario.start_q needs {eng.nv} angles, got {len(scenario.start_q)}")
    else:
        q0 = np.array(scenario.start_q)
    eng.reset(q0)
    budget = scenario.approach_budget(nominal)
    n_max = math.ceil((budget + ref.t1 - t_hold + scenario.settle_time) / dt)
    n_max += 2 * hold + 2
    sensor_rng, mat_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    mat = eng.make_mat(scenario.mat, n_max, mat_rng)
    source = make_source(
        scenario.force_source,
        eng,
        nominal,
        scenario.sensor,
        robot,
        mat,
        scenario.tool_mass,
        scenario.arm_mass_scale,
        dt,
        n_max,
        sensor_rng,
    )
    log = TickLog(n_max, eng.nv)
    loop = ClosedLoop(
        scenario,
        controller,
        eng,
        source,
        mat,
        log,
        t_hold,
        hold,
        _command_mode(controller, command, robot, dt),
        raise_on_warning,
    )
    loop.observer = recorder
    loop.approach_budget = budget
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_max, unit="tick", desc=scenario.name, leave=False)
    start = time.perf_counter()
    try:
        n = loop.run(n_max, bar, reference_grid(ref, t_hold, dt))
    finally:
        if bar is not None:
            bar.close()
        if recorder is not None:
            recorder.close()
    loop_time = time.perf_counter() - start - (recorder.seconds if recorder is not None else 0.0)
    return _result(
        scenario, seed, eng, nominal, log, n, loop, mat, dt, ctrl_dt, robot, loop_time, shape
    )


def _describe(robot: RobotModel) -> str:
    return f"{robot.name!r} ({robot.nv} joints)"


def resolve_robot(scenario: Scenario, controller: Any, robot: RobotModel | None) -> RobotModel:
    """The arm to simulate: ``robot``, else ``scenario.robot``, else the default Gen2 (a
    controller's own ``robot`` is only checked against it, so a controller built on a modified
    model of the same arm still runs in the nominal scene).

    Raises ParameterError when they disagree: ``robot`` and ``scenario.robot`` with other names
    or joint counts, or a controller whose ``robot`` has another joint count or other joint
    names than the simulated arm (its torques would not fit the scene's motors).
    """
    if robot is not None and not isinstance(robot, RobotModel):
        raise ParameterError(f"robot must be a kdtransfer RobotModel, got {type(robot).__name__}")
    scn_robot = scenario.robot
    ctrl_robot = getattr(controller, "robot", None)
    if not isinstance(ctrl_robot, RobotModel):
        ctrl_robot = None
    if robot is not None and scn_robot is not None and robot is not scn_robot:
        if robot.name != scn_robot.name or robot.joint_names != scn_robot.joint_names:
            raise ParameterError(
                f"simulate(robot=...) is {_describe(robot)} but the scenario {scenario.name!r} "
                f"was made for {_describe(scn_robot)}"
            )
    chosen = robot or scn_robot or default_robot()
    if ctrl_robot is not None and ctrl_robot is not chosen:
        if ctrl_robot.nv != chosen.nv or ctrl_robot.joint_names != chosen.joint_names:
            raise ParameterError(
                f"the controller was built for {_describe(ctrl_robot)} but the scene simulates "
                f"{_describe(chosen)}: build the controller with the simulated robot or pass "
                "robot= / Scenario(robot=...) to match it"
            )
    return chosen


def make_engine(
    scenario: Scenario,
    engine: str = "mujoco",
    contact: Any = None,
    *,
    robot: RobotModel | None = None,
    nominal: SurfaceFrame | None = None,
    shape: SurfaceShape | None = None,
) -> SimEngine:
    """The engine named ``engine`` with ``scenario``'s world (perturbations applied).

    ``robot``: the simulated arm (None: ``scenario.robot``, else the Gen2); ``nominal``: the
    surface the controller is told about (None: ``scenario.surface``, else the robot's
    ``default_surface()``); ``shape``: the true surface (None: ``scenario.true_shape(nominal)``).
    MuJoCo: ``build_scene`` of the scenario's fields wrapped in a :class:`MuJoCoEngine`; Drake:
    :class:`kdtransfer.sim.drake.DrakeEngine` (imported only when asked for; it refuses what it
    cannot build with UnsupportedScenarioError).
    """
    engine = check_engine(engine)
    if robot is None:
        robot = scenario.robot if scenario.robot is not None else default_robot()
    if nominal is None:
        nominal = robot.default_surface() if scenario.surface is None else scenario.surface
    if shape is None:
        shape = scenario.true_shape(nominal)
    if engine == "drake":
        from kdtransfer.sim.drake import DrakeEngine

        return DrakeEngine(scenario, contact, robot=robot, nominal=nominal, shape=shape)
    if contact is not None:
        raise ParameterError(
            "contact: a DrakeContact is for engine='drake'; MuJoCo's contact is set by the "
            f"scenario's surface_stiffness / surface_solimp, got contact={contact!r}"
        )
    scene = build_scene(
        scenario.surface_offset,
        scenario.surface_tilt_deg,
        scenario.friction,
        scenario.tool_mass,
        scenario.surface_stiffness,
        scenario.arm_mass_scale,
        scenario.surface_solimp,
        robot=robot,
        surface=nominal,
        shape=shape,
    )
    return MuJoCoEngine(scene)


def reference_grid(
    ref: Reference, t_hold: float, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray, list[float], int]:
    """The reference sampled at the clock values ``c_k = t_hold + k·dt`` (s), k = 0 … k_end.

    ``k_end`` is the first k with ``c_k ≥ ref.t1``; every later clock value samples the same
    (clamped) last sample. The interpolation is ``Reference.sample_into``'s, element for element
    (same index search, same weights, same ``(1 − w)·q_i + w·q_{i+1}``), so the table is
    bit-identical to sampling tick by tick.

    Returns:
        ``(p, v, a, force, k_end)``: p, v, a (k_end + 2, 2) read-only with a last row of NaN
        (row :data:`~kdtransfer.sim.loop.NAN_ROW`), force a list of k_end + 1 floats.
    """
    tl = np.asarray(ref.t, dtype=float)
    n = tl.shape[0]
    t1 = float(tl[-1])
    if not (math.isfinite(t_hold) and math.isfinite(dt) and dt > 0.0):
        raise ParameterError(f"reference_grid needs finite t_hold and dt > 0, got {t_hold}, {dt}")
    k_end = max(0, math.ceil((t1 - t_hold) / dt))
    k_end += 2  # margin for the rounding of t_hold + k·dt; trimmed below
    c = t_hold + np.arange(k_end + 1) * dt
    k_end = int(np.argmax(c >= t1))
    c = c[: k_end + 1]
    idx = np.zeros(c.shape[0], dtype=np.int64)
    w = np.zeros(c.shape[0])
    mid = (c > tl[0]) & (c < t1)
    cm = c[mid]
    if cm.size:
        if ref.dt is not None:
            i = np.minimum(((cm - tl[0]) / ref.dt).astype(np.int64), n - 2)
            down = cm < tl[i]
            up = ~down & (cm >= tl[i + 1])
            i = i - down + up
        else:
            i = np.searchsorted(tl, cm, side="right") - 1
        t_i = tl[i]
        idx[mid] = i
        w[mid] = (cm - t_i) / (tl[i + 1] - t_i)
    idx[c >= t1] = n - 1
    j = np.minimum(idx + 1, n - 1)
    u = 1.0 - w
    exact = (w == 0.0)[:, None]
    out = []
    for arr in (ref.p, ref.v, ref.a):
        arr = np.asarray(arr, dtype=float)
        val = np.where(exact, arr[idx], u[:, None] * arr[idx] + w[:, None] * arr[j])
        val = np.vstack([val, np.full((1, 2), np.nan)])
        val.setflags(write=False)
        out.append(val)
    f = np.asarray(ref.force, dtype=float)
    force = np.where(w == 0.0, f[idx], u * f[idx] + w * f[j]).tolist()
    return out[0], out[1], out[2], force, k_end


def _command_mode(controller: Any, mode: str, robot: RobotModel, dt: float) -> Any:
    """The velocity servo for a controller whose ``command`` kind is ``"velocity"``
    (:func:`kdtransfer.interface.command_kind`), else :func:`make_command`'s ``mode``."""
    if command_kind(controller) == "velocity":
        mode = "velocity"
    return make_command(mode, robot, dt)


def _result(scn, seed, eng, nominal, log, n, loop, mat, dt, ctrl_dt, robot, loop_time, shape):
    arrays = log.finish(n)
    height = shape.distance(arrays["tip_pos"])
    if "surface_step" in loop.events:
        height = height - np.where(
            arrays["t"] >= loop.events["surface_step"], loop.surface_shift, 0.0
        )
    mat_t, frames, sums = mat.captured()
    res = TrialResult(
        scenario=scn,
        seed=int(seed),
        dt=dt,
        controller_dt=ctrl_dt,
        surface=nominal,
        true_surface=eng.surface,
        surface_shape=shape,
        height=height,
        mat_t=mat_t,
        mat_frames=frames,
        mat_sum=sums,
        stroke_start=loop.stroke_start,
        stroke_end=loop.stroke_end,
        events=dict(loop.events),
        warnings=list(loop.warnings),
        wall_time=loop_time,
        **arrays,
    )
    res.metrics = compute_metrics(res, robot.limits, loop_time, loop.warning_count)
    _, res.stroke_failure = stroke_failure(res)
    if res.stroke_failure:
        warnings.warn(res.stroke_failure, StrokeNotStartedWarning, stacklevel=3)
    return res
