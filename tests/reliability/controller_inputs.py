"""Fuzzed controller inputs from hypothesis-drawn *recipes*, and an independent validity oracle.

Drawing every float of every tick through hypothesis costs ~8 ms a tick on the shared 2-core
machine, so each tick is one hypothesis-drawn 128-bit integer, its *recipe*: bit fields choose
the structure (which fields are broken and how, how far the joints jump, what the clocks do)
and a NumPy generator seeded with the recipe fills in the continuous values. Recipe 0 is a
nominal tick; a failing case is reproduced exactly by its printed recipes.

A tick mixes

* nominal values around the drawing posture (pen near the mat, small speeds, drawing forces),
* legal but hostile values (joint jumps of up to 3 rad, speeds up to 2.5 rad/s, targets up to
  0.45 m from the mat centre, force requests up to twice the cap or 999 N, measured forces up
  to 60 N, time stamps that jump ahead or repeat),
* in about half of the ticks, broken fields: NaN, ±inf, 1e6, 1e300, wrong shapes (0-9
  elements, 2-D), objects that are not arrays, negative or absurd force references, time going
  backwards, non-finite or non-numeric time stamps.

The oracle (:func:`state_invalid`, :func:`setpoint_invalid`) writes the controller's documented
input rules (``kdtransfer.control.shared.input_checks`` and ``hybrid.py`` docstrings) in plain
NumPy, without
calling the controller's own checker.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from kdtransfer.control import RobotState, Setpoint
from kdtransfer.control.shared import input_checks as S
from kdtransfer.robot.limits import JointLimits

SPECIALS = (math.nan, math.inf, -math.inf, 1e6, -1e6, 1e300, -1e300)
NOT_ARRAYS = (None, "abc", object(), [["a", "b"]], {"q": 1}, b"\x00" * 6)
NOT_NUMBERS = (None, "abc", np.array([1.0, 2.0]))
FIELDS = ("q", "v", "force", "tangential", "p", "sp_v", "sp_a", "sp_force")
RECIPE_BITS = 128


class Bits:
    """Reads bit fields, low bits first, off a hash of the recipe (hypothesis draws integers
    with many zero high bits; hashing spreads every recipe but 0 over all fields)."""

    def __init__(self, recipe: int) -> None:
        if recipe == 0:
            self.x = 0
        else:
            raw = recipe.to_bytes(RECIPE_BITS // 8, "little")
            digest = hashlib.blake2b(raw, digest_size=RECIPE_BITS // 8).digest()
            self.x = int.from_bytes(digest, "little")

    def take(self, n: int) -> int:
        out = self.x & ((1 << n) - 1)
        self.x >>= n
        return out

    def pick(self, options: tuple):
        return options[self.take(3) % len(options)]


def _broken_vector(base: np.ndarray, b: Bits) -> object:
    kind = b.take(2)
    n = base.size
    if kind == 0:
        out = base.copy()
        out[b.take(3) % n] = b.pick(SPECIALS)
        return out
    if kind == 1:
        size = (n + 1 + b.take(3)) % (n + 4)  # 0 .. n+3, never n
        return np.resize(base, size if size != n else n + 1)
    if kind == 2:
        return base.reshape(1, n) if b.take(1) else base.reshape(n, 1)
    return b.pick(NOT_ARRAYS)


def _broken_scalar(b: Bits) -> object:
    return b.pick(SPECIALS) if b.take(1) else b.pick(NOT_NUMBERS)


class Clock:
    """The state and setpoint clocks of one case, advanced tick by tick by the recipes."""

    def __init__(self, dt: float, t0: float = 0.0) -> None:
        self.dt = dt
        self.t_state = self.t_sp = t0

    def _advance(self, t: float, kind: int, rng: np.random.Generator) -> float:
        if kind < 11:  # most ticks: one period
            return t + self.dt
        if kind < 13:  # repeated
            return t
        if kind < 14:  # jump ahead
            return t + rng.uniform(0.01, 10.0)
        return t - rng.uniform(1e-6, 10.0)  # backwards

    def state_time(self, b: Bits, rng: np.random.Generator) -> object:
        kind = b.take(5)
        if kind == 31:
            return b.pick((math.nan, math.inf, -math.inf, "0.1"))
        self.t_state = self._advance(self.t_state, kind % 16, rng)
        return self.t_state

    def setpoint_time(self, b: Bits, rng: np.random.Generator) -> object:
        kind = b.take(5)
        if kind >= 30:
            return None
        if kind >= 28:
            return b.pick((math.nan, math.inf, -math.inf, "0.1", np.array([0.1])))
        self.t_sp = self._advance(self.t_sp, kind % 16, rng)
        return self.t_sp


def make_tick(recipe: int, q_nominal: np.ndarray, clock: Clock) -> tuple[RobotState, Setpoint]:
    """The (state, setpoint) of one tick from its recipe."""
    b = Bits(recipe)
    rng = np.random.default_rng(recipe)
    nv = q_nominal.size
    broken = set()
    if b.take(1):
        mask = b.take(len(FIELDS)) or (1 << (b.take(3) % len(FIELDS)))
        broken = {f for i, f in enumerate(FIELDS) if mask >> i & 1}
    q = q_nominal + rng.uniform(-1, 1, nv) * b.pick((0.02,) * 6 + (0.3, 3.0))
    v = rng.uniform(-1, 1, nv) * b.pick((0.0, 0.0, 0.2, 0.2, 0.2, 0.2, 0.5, 2.5))
    force: object = rng.uniform(-5.0, 60.0) if b.take(2) else b.pick((0.0, 0.5, 5.0, 15.0))
    tangential: object = None
    if b.take(2) == 0 or "tangential" in broken:
        tangential = rng.uniform(-20.0, 20.0, 2)
    p = rng.uniform(-1, 1, 2) * b.pick((0.1, 0.1, 0.1, 0.3, 0.45))
    sp_v = rng.uniform(-1, 1, 2) * b.pick((0.0, 0.2, 0.2, 0.7))
    sp_a = rng.uniform(-1, 1, 2) * b.pick((0.0, 2.0, 2.0, 14.0))
    f_kind = b.take(2)
    if f_kind < 2:
        sp_force: object = rng.uniform(0.0, 30.0)  # up to twice the default cap
    elif f_kind == 2:
        sp_force = b.pick((0.0, 8.0, 15.0, 50.0, 999.0))
    else:
        sp_force = 0.0
    out = {"q": q, "v": v, "tangential": tangential, "p": p, "sp_v": sp_v, "sp_a": sp_a}
    for name in broken & out.keys():
        out[name] = _broken_vector(np.asarray(out[name], dtype=float), b)
    if "force" in broken:
        force = _broken_scalar(b)
    if "sp_force" in broken:
        kind = b.take(2)
        if kind == 0:
            sp_force = -rng.uniform(1e-9, 1e3)
        elif kind == 1:
            sp_force = b.pick((1e4, 1e6, 1e300))
        else:
            sp_force = _broken_scalar(b)
    if "p" in broken and b.take(1):
        out["p"] = rng.uniform(-1, 1, 2) * b.pick((5.0, 1e3, 1e6))  # far out of reach
    if b.take(1):  # lists are legal too
        out["q"] = out["q"].tolist() if isinstance(out["q"], np.ndarray) else out["q"]
    state = RobotState(out["q"], out["v"], force, out["tangential"], clock.state_time(b, rng))
    sp = Setpoint(out["p"], out["sp_v"], out["sp_a"], sp_force, clock.setpoint_time(b, rng))
    return state, sp


# ---------------------------------------------------------------------- the oracle
def _finite_vector(x: object, n: int) -> np.ndarray | None:
    if x is None or isinstance(x, str | bytes | dict):
        return None
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        return None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        return None
    return arr


def _finite_scalar(x: object) -> float | None:
    if x is None or isinstance(x, str | bytes | np.ndarray):
        return None
    f = float(x)  # type: ignore[arg-type]
    return f if math.isfinite(f) else None


def state_invalid(s: RobotState, limits: JointLimits) -> str | None:
    """Why the controller must reject ``s`` on its own (ignoring time), or None."""
    nv = limits.velocity.size
    q, v = _finite_vector(s.q, nv), _finite_vector(s.v, nv)
    if q is None or v is None:
        return "q or v not finite (nv,)"
    lo, hi = limits.position_lower - S.Q_SLACK, limits.position_upper + S.Q_SLACK
    if np.any(q < lo) or np.any(q > hi):
        return "q outside the joint limits"
    if np.any(np.abs(v) > S.V_SLACK * limits.velocity):
        return "v beyond 3x the speed limit"
    f = _finite_scalar(s.force)
    if f is None or abs(f) > S.MAX_MEASURED_FORCE:
        return "force not finite or absurd"
    if s.tangential is not None:
        tan = _finite_vector(s.tangential, 2)
        if tan is None or np.any(np.abs(tan) > S.MAX_MEASURED_FORCE):
            return "tangential force not finite (2,)"
    return None


def time_invalid(t: object) -> bool:
    """A time stamp must be a finite int or float (None is allowed: untimed)."""
    return t is not None and not (
        isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t)
    )


def setpoint_invalid(sp: Setpoint) -> str | None:
    """Why the controller must reject ``sp`` on its own (ignoring time), or None."""
    p, v, a = (_finite_vector(x, 2) for x in (sp.p, sp.v, sp.a))
    if p is None or v is None or a is None:
        return "p, v or a not finite (2,)"
    if np.hypot(*p) > S.MAX_TARGET_DISTANCE:
        return "target out of reach"
    if np.hypot(*v) > S.MAX_SETPOINT_SPEED or np.hypot(*a) > S.MAX_SETPOINT_ACCELERATION:
        return "speed or acceleration absurd"
    f = _finite_scalar(sp.force)
    if f is None or not (0.0 <= f <= S.MAX_FORCE_REQUEST):
        return "force request negative, absurd or not finite"
    return None


def copy_inputs(s: RobotState, sp: Setpoint) -> tuple:
    """Copies of every field (to check that the controller does not write into its inputs)."""

    def c(x: object) -> object:
        return x.copy() if isinstance(x, np.ndarray) else list(x) if isinstance(x, list) else x

    fields = (s.q, s.v, s.force, s.tangential, s.t, sp.p, sp.v, sp.a, sp.force, sp.t)
    return tuple(c(x) for x in fields)


def same_inputs(before: tuple, s: RobotState, sp: Setpoint) -> bool:
    after = (s.q, s.v, s.force, s.tangential, s.t, sp.p, sp.v, sp.a, sp.force, sp.t)
    for x, y in zip(before, after, strict=True):
        if isinstance(x, np.ndarray):
            if not (
                isinstance(y, np.ndarray)
                and x.shape == y.shape
                and x.dtype == y.dtype
                and x.tobytes() == y.tobytes()
            ):
                return False
        elif isinstance(x, float) and math.isnan(x):
            if not (isinstance(y, float) and math.isnan(y)):
                return False
        elif not (x is y or x == y):
            return False
    return True
