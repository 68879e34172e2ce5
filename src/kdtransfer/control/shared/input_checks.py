"""Input validation at the controller boundary. Nothing here raises; it reports.

A state is valid when q and v have shape (nv,), are finite, q is within the joint limits
widened by ``Q_SLACK`` rad and |v| ≤ ``V_SLACK`` × the speed limit, and the measured forces are
finite with |f| ≤ ``MAX_MEASURED_FORCE``. A setpoint is valid when p, v, a have shape (2,),
are finite, |p| ≤ ``MAX_TARGET_DISTANCE``, |v| ≤ ``MAX_SETPOINT_SPEED``,
|a| ≤ ``MAX_SETPOINT_ACCELERATION`` and 0 ≤ force ≤ ``MAX_FORCE_REQUEST``; forces above the
controller's cap are valid but clipped to it. :meth:`InputChecker.state` and
:meth:`InputChecker.setpoint` return the parsed values as a tuple, or an :class:`InvalidInput`:
the reason (naming the field, what was expected and what was got) and, for a state, the q and
v that are still usable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from kdtransfer.interface.messages import RobotState, Setpoint
from kdtransfer.robot.limits import JointLimits

Q_SLACK = 0.5  # rad
V_SLACK = 3.0  # × speed limit
MAX_MEASURED_FORCE = 1e3  # N
MAX_TARGET_DISTANCE = 0.5  # m from the surface origin
MAX_SETPOINT_SPEED = 1.0  # m/s
MAX_SETPOINT_ACCELERATION = 20.0  # m/s²
MAX_FORCE_REQUEST = 1e3  # N


def _vector(x: object, n: int) -> np.ndarray | None:
    """x as a float64 vector of shape (n,), or None. Finiteness is left to the range checks
    (written so that NaN fails them), which read the values as Python floats anyway."""
    if type(x) is np.ndarray and x.shape == (n,) and x.dtype == np.float64:
        arr = x
    else:
        try:
            arr = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            return None
        if arr.shape != (n,):
            return None
    return arr


def describe(x: object) -> str:
    """What a value is, for error messages: "array of shape (3,)", "float nan", "None", …"""
    if x is None:
        return "None"
    if isinstance(x, np.ndarray):
        return f"array of shape {x.shape} and dtype {x.dtype}"
    if isinstance(x, (list, tuple)):
        return f"{type(x).__name__} of length {len(x)}"
    if isinstance(x, (int, float, np.floating, np.integer)):
        return f"{type(x).__name__} {x!r}"
    return type(x).__name__


def _scalar(x: object) -> float | None:
    try:
        f = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _all_finite(values: list[float]) -> bool:
    isfinite = math.isfinite
    for x in values:
        if not isfinite(x):
            return False
    return True


def _in_box(values: list[float], lo: list[float], hi: list[float]) -> bool:
    """All lo ≤ x ≤ hi; False for NaN (every comparison with NaN is False)."""
    for x, a, b in zip(values, lo, hi, strict=True):
        if not (a <= x <= b):
            return False
    return True


@dataclass(frozen=True, slots=True)
class InvalidInput:
    """Why a state or setpoint was rejected (``reason``, also its ``str``); for a state,
    ``q``/``v`` are kept when finite, well shaped and in range (a state whose forces alone are
    bad, or that is merely out of range, can still be damped safely), else None."""

    reason: str
    q: np.ndarray | None = None
    v: np.ndarray | None = None

    def __str__(self) -> str:
        return self.reason


class InputChecker:
    """Checks states and setpoints with plain Python loops (faster than NumPy at size 6)."""

    def __init__(self, limits: JointLimits) -> None:
        self.nv = len(limits.velocity)
        self.q_lo = (limits.position_lower - Q_SLACK).tolist()
        self.q_hi = (limits.position_upper + Q_SLACK).tolist()
        self.v_hi = (V_SLACK * limits.velocity).tolist()
        self.v_lo = (-V_SLACK * limits.velocity).tolist()
        self.bounds = {
            "q_lo": np.array(self.q_lo),
            "q_hi": np.array(self.q_hi),
            "v_lo": np.array(self.v_lo),
            "v_hi": np.array(self.v_hi),
        }
        self._t_lo = [-MAX_MEASURED_FORCE] * 2
        self._t_hi = [MAX_MEASURED_FORCE] * 2

    def expressions(
        self,
        q: ca.SX,
        v: ca.SX,
        inputs: dict[str, ca.SX],
        reference: dict[str, ca.SX],
        bounds: dict[str, ca.SX],
    ) -> tuple[ca.SX, ca.SX]:
        """The value checks of :meth:`state` and :meth:`setpoint` as 0/1 CasADi expressions
        (the compiled kernel's fast path; shapes and types are checked before, in Python).
        Every comparison is written so that NaN fails it, and every bound is finite, so inf
        fails too. ``inputs``: force, tangential, has_tangential, sp_force; ``reference``:
        the plane task's p_ref, v_ref, a_ref; ``bounds``: the symbols of :attr:`bounds`."""
        q_lo, q_hi, v_lo, v_hi = bounds["q_lo"], bounds["q_hi"], bounds["v_lo"], bounds["v_hi"]
        tan = inputs["tangential"]
        tan_ok = ca.logic_or(
            inputs["has_tangential"] < 0.5, ca.mmin(ca.fabs(tan) <= MAX_MEASURED_FORCE)
        )
        state_ok = ca.mmin(
            ca.vertcat(
                q_lo <= q,
                q <= q_hi,
                v_lo <= v,
                v <= v_hi,
                ca.fabs(inputs["force"]) <= MAX_MEASURED_FORCE,
                tan_ok,
            )
        )
        p, vel, acc, f = (
            reference["p_ref"],
            reference["v_ref"],
            reference["a_ref"],
            inputs["sp_force"],
        )
        setpoint_ok = ca.mmin(
            ca.vertcat(
                ca.sumsqr(p) <= MAX_TARGET_DISTANCE**2,
                ca.sumsqr(vel) <= MAX_SETPOINT_SPEED**2,
                ca.sumsqr(acc) <= MAX_SETPOINT_ACCELERATION**2,
                0.0 <= f,
                f <= MAX_FORCE_REQUEST,
            )
        )
        return state_ok, setpoint_ok

    def state(
        self, s: object
    ) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None] | InvalidInput:
        """(q, v, force, tangential) or why the state is invalid."""
        if not isinstance(s, RobotState):
            return InvalidInput(f"state must be a kdtransfer RobotState, got {describe(s)}")
        nv = self.nv
        q = _vector(s.q, nv)
        v = _vector(s.v, nv)
        for name, arr, given in (("q", q, s.q), ("v", v, s.v)):
            if arr is None or not _all_finite(arr.tolist()):
                what = describe(given) if arr is None else "non-finite values"
                return InvalidInput(
                    f"RobotState.{name} must be a finite float array of shape ({nv},), got {what}"
                )
        if q is None or v is None:  # (checked above; for the type checker)
            return InvalidInput("q and v must be arrays")
        ql, vl = q.tolist(), v.tolist()
        if not _in_box(ql, self.q_lo, self.q_hi):
            return InvalidInput("q is outside the joint limits", q, v)
        if not _in_box(vl, self.v_lo, self.v_hi):
            return InvalidInput("v exceeds 3x the joint speed limits", q, v)
        # q and v are valid from here on: a reason carries them (the safe hold uses them)
        if np.ndim(s.force) != 0:
            return InvalidInput(
                "RobotState.force must be a scalar normal force in N, got "
                f"{describe(s.force)} (a tip force/torque vector goes in RobotState.wrench)",
                q,
                v,
            )
        f = _scalar(s.force)
        if f is None or abs(f) > MAX_MEASURED_FORCE:
            return InvalidInput(
                f"RobotState.force must be finite with |f| <= {MAX_MEASURED_FORCE:g} N, "
                f"got {describe(s.force)}",
                q,
                v,
            )
        if s.wrench is not None:
            w = _vector(s.wrench, 6)
            if w is None or not _in_box(
                w.tolist(), [-MAX_MEASURED_FORCE] * 6, [MAX_MEASURED_FORCE] * 6
            ):
                return InvalidInput(
                    "RobotState.wrench must be None or a finite array of shape (6,) "
                    f"(force N, torque N·m, world frame at the tip), got {describe(s.wrench)}",
                    q,
                    v,
                )
        tan = None
        if s.tangential is not None:
            tan = _vector(s.tangential, 2)
            if tan is None or not _in_box(tan.tolist(), self._t_lo, self._t_hi):
                return InvalidInput(
                    "RobotState.tangential must be None or a finite array of shape (2,) with "
                    f"|f| <= 1000 N, got {describe(s.tangential)}",
                    q,
                    v,
                )
        return q, v, f, tan

    def setpoint(
        self, sp: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | InvalidInput:
        """(p, v, a, force) or why the setpoint is invalid (q and v None)."""
        if not isinstance(sp, Setpoint):
            return InvalidInput(f"setpoint must be a kdtransfer Setpoint, got {describe(sp)}")
        p, v, a = _vector(sp.p, 2), _vector(sp.v, 2), _vector(sp.a, 2)
        for name, arr, given in (("p", p, sp.p), ("v", v, sp.v), ("a", a, sp.a)):
            if arr is None:
                return InvalidInput(
                    f"Setpoint.{name} must be a finite float array of shape (2,), "
                    f"got {describe(given)}"
                )
        if p is None or v is None or a is None:  # (checked above; for the type checker)
            return InvalidInput("p, v and a must be arrays")
        # written as `not (x <= bound)` so that NaN (and inf) fail
        px, py = p.tolist()
        if not (px * px + py * py <= MAX_TARGET_DISTANCE**2):
            return InvalidInput(
                "setpoint position must be finite and within 0.5 m of the surface origin"
            )
        vx, vy = v.tolist()
        if not (vx * vx + vy * vy <= MAX_SETPOINT_SPEED**2):
            return InvalidInput("setpoint speed must be finite and at most 1 m/s")
        ax, ay = a.tolist()
        if not (ax * ax + ay * ay <= MAX_SETPOINT_ACCELERATION**2):
            return InvalidInput("setpoint acceleration must be finite and at most 20 m/s²")
        f = _scalar(sp.force)
        if f is None or f < 0.0 or f > MAX_FORCE_REQUEST:
            return InvalidInput(
                f"Setpoint.force must be a finite number in [0, 1000] N, got {describe(sp.force)}"
            )
        return p, v, a, f
