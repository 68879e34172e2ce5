"""The per-sample drawing reference handed to the controller, the simulator and the pipeline.

A :class:`Reference` is a table of samples ``(t_i, p_i, v_i, a_i, f_i)``:

* ``t`` (k,) time, s, strictly increasing;
* ``p`` (k, 2) in-plane pen-tip position (x, y) in the *surface frame*, m;
* ``v`` (k, 2) in-plane velocity, m/s;
* ``a`` (k, 2) in-plane acceleration, m/s²;
* ``force`` (k,) desired normal pressing force, N, >= 0.

The surface frame is the one of :mod:`kdtransfer.interface.messages`: x, y in the drawing plane
(origin at the mat centre, x along the drawing direction), z along the outward normal.

Between samples every channel is interpolated linearly,
``q(t) = q_i + (t - t_i) / (t_{i+1} - t_i) · (q_{i+1} - q_i)``; outside ``[t0, t1]`` the first
or last sample is returned unchanged (clamped, including its v and a; references produced by
:func:`kdtransfer.tracking.retime` start and end at rest, so the clamped v and a are zero).
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import Setpoint

# Relative tolerance under which a time grid counts as uniform (index found by arithmetic).
_UNIFORM_RTOL = 1e-9


def _as_readonly(x: ArrayLike, name: str, shape_tail: tuple[int, ...], k: int | None) -> FloatArray:
    arr = np.array(x, dtype=float, copy=True)
    if arr.ndim != 1 + len(shape_tail) or arr.shape[1:] != shape_tail:
        want = "(k,)" if not shape_tail else f"(k, {', '.join(map(str, shape_tail))})"
        raise ShapeError(f"Reference: {name} must have shape {want}, got {arr.shape}")
    if k is not None and arr.shape[0] != k:
        raise ShapeError(
            f"Reference: {name} has {arr.shape[0]} samples but t has {k}; all channels need one "
            "value per time stamp"
        )
    if not np.all(np.isfinite(arr)):
        bad = int(np.flatnonzero((~np.isfinite(arr.reshape(arr.shape[0], -1))).any(axis=1))[0])
        raise NonFiniteError(f"Reference: {name} holds NaN/inf (first at sample {bad}); all finite")
    arr.setflags(write=False)
    return arr


class Reference:
    """Time-indexed in-plane path and normal force in the surface frame.

    Args:
        t: sample times, s, shape (k,), k >= 1, strictly increasing.
        p: positions, m, shape (k, 2).
        v: velocities, m/s, shape (k, 2).
        a: accelerations, m/s², shape (k, 2).
        force: normal force, N, shape (k,), every value >= 0.

    Raises:
        ShapeError: wrong shapes or mismatched lengths (or no samples).
        NonFiniteError: NaN or infinity anywhere.
        ParameterError: time not strictly increasing, or a negative force.

    The arrays are copied and made read-only; derive new references with :meth:`shifted` and
    :meth:`with_force`.
    """

    __slots__ = ("_a", "_dt", "_f", "_p", "_t", "_tlist", "_v")

    def __init__(
        self, t: ArrayLike, p: ArrayLike, v: ArrayLike, a: ArrayLike, force: ArrayLike
    ) -> None:
        tt = _as_readonly(t, "t", (), None)
        k = tt.shape[0]
        if k == 0:
            raise ShapeError("Reference: needs at least one sample, got an empty t")
        dts = np.diff(tt)
        if np.any(dts <= 0.0):
            i = int(np.flatnonzero(dts <= 0.0)[0])
            raise ParameterError(
                f"Reference: t must be strictly increasing; t[{i + 1}] = {tt[i + 1]!r} s is not "
                f"after t[{i}] = {tt[i]!r} s"
            )
        self._t = tt
        self._p = _as_readonly(p, "p", (2,), k)
        self._v = _as_readonly(v, "v", (2,), k)
        self._a = _as_readonly(a, "a", (2,), k)
        self._f = _as_readonly(force, "force", (), k)
        if np.any(self._f < 0.0):
            i = int(np.flatnonzero(self._f < 0.0)[0])
            raise ParameterError(
                f"Reference: force must be >= 0 N (pressing), got {self._f[i]!r} at sample {i}"
            )
        # Uniform grid: the sample index is found by arithmetic; otherwise by bisection.
        self._dt: float | None = None
        if k >= 2:
            dt = (tt[-1] - tt[0]) / (k - 1)
            if np.all(np.abs(dts - dt) <= _UNIFORM_RTOL * max(dt, abs(tt[-1]))):
                self._dt = float(dt)
        self._tlist = tt.tolist()

    # ------------------------------------------------------------------ properties
    @property
    def t(self) -> FloatArray:
        """Sample times, s, (k,) (read-only)."""
        return self._t

    @property
    def p(self) -> FloatArray:
        """Positions in the surface frame, m, (k, 2) (read-only)."""
        return self._p

    @property
    def v(self) -> FloatArray:
        """Velocities, m/s, (k, 2) (read-only)."""
        return self._v

    @property
    def a(self) -> FloatArray:
        """Accelerations, m/s², (k, 2) (read-only)."""
        return self._a

    @property
    def force(self) -> FloatArray:
        """Normal force, N, (k,) (read-only)."""
        return self._f

    @property
    def t0(self) -> float:
        """Time of the first sample, s."""
        return float(self._t[0])

    @property
    def t1(self) -> float:
        """Time of the last sample, s."""
        return float(self._t[-1])

    @property
    def duration(self) -> float:
        """``t1 - t0``, s."""
        return self.t1 - self.t0

    @property
    def dt(self) -> float | None:
        """The sample period, s, if the grid is uniform, else None."""
        return self._dt

    def __len__(self) -> int:
        return int(self._t.shape[0])

    def __repr__(self) -> str:
        return (
            f"Reference(k={len(self)}, t=[{self.t0:.4f}, {self.t1:.4f}] s, "
            f"peak force={float(self._f.max()):.3g} N)"
        )

    # ------------------------------------------------------------------ sampling
    def _locate(self, t: float) -> tuple[int, float]:
        """Index i and weight w with ``q(t) = (1 - w) q_i + w q_{i+1}`` (clamped)."""
        tl = self._tlist
        n = len(tl)
        if not (t > tl[0]):  # also catches t == t0; NaN was rejected by the caller
            return 0, 0.0
        if t >= tl[-1]:
            return n - 1, 0.0
        if self._dt is not None:
            i = min(int((t - tl[0]) / self._dt), n - 2)
            # Guard the floor against round-off at the sample boundaries.
            if t < tl[i]:
                i -= 1
            elif t >= tl[i + 1]:
                i += 1
        else:
            i = bisect.bisect_right(tl, t) - 1
        t_i = tl[i]
        return i, (t - t_i) / (tl[i + 1] - t_i)

    def sample(self, t: float) -> Setpoint:
        """The interpolated setpoint at time ``t`` (s), as a new :class:`Setpoint`.

        ``Setpoint.t`` is ``t`` itself (not clamped), so a controller can tell time is advancing.
        """
        sp = Setpoint(p=np.empty(2), v=np.empty(2), a=np.empty(2))
        return self.sample_into(t, sp)

    def sample_into(self, t: float, setpoint: Setpoint) -> Setpoint:
        """Fill ``setpoint`` in place with the value at time ``t`` (s) and return it.

        No array is allocated: ``setpoint.p``, ``.v`` and ``.a`` must be writable float arrays of
        shape (2,); they are overwritten element by element, ``force`` and ``t`` are set.

        Raises:
            NonFiniteError: ``t`` is NaN or infinite.
            ShapeError: the setpoint's arrays are not of shape (2,).
        """
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"Reference.sample: t must be finite, got {t!r}")
        sp_p, sp_v, sp_a = setpoint.p, setpoint.v, setpoint.a
        if sp_p.shape != (2,) or sp_v.shape != (2,) or sp_a.shape != (2,):
            raise ShapeError(
                "Reference.sample_into: setpoint.p, .v, .a must have shape (2,), got "
                f"{sp_p.shape}, {sp_v.shape}, {sp_a.shape}"
            )
        i, w = self._locate(t)
        p, v, a, f = self._p, self._v, self._a, self._f
        if w == 0.0:
            sp_p[0], sp_p[1] = p[i, 0], p[i, 1]
            sp_v[0], sp_v[1] = v[i, 0], v[i, 1]
            sp_a[0], sp_a[1] = a[i, 0], a[i, 1]
            setpoint.force = float(f[i])
        else:
            j = i + 1
            u = 1.0 - w
            sp_p[0] = u * p[i, 0] + w * p[j, 0]
            sp_p[1] = u * p[i, 1] + w * p[j, 1]
            sp_v[0] = u * v[i, 0] + w * v[j, 0]
            sp_v[1] = u * v[i, 1] + w * v[j, 1]
            sp_a[0] = u * a[i, 0] + w * a[j, 0]
            sp_a[1] = u * a[i, 1] + w * a[j, 1]
            setpoint.force = float(u * f[i] + w * f[j])
        setpoint.t = t
        return setpoint

    def sample_many(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Vectorised :meth:`sample`: ``(p (m, 2), v (m, 2), a (m, 2), force (m,))`` at times t.

        Same linear interpolation and end clamping as :meth:`sample`.
        """
        tq = np.asarray(t, dtype=float).reshape(-1)
        if not np.all(np.isfinite(tq)):
            raise NonFiniteError("Reference.sample_many: t must be finite")
        cols = [np.interp(tq, self._t, self._p[:, c]) for c in range(2)]
        p = np.stack(cols, axis=1)
        v = np.stack([np.interp(tq, self._t, self._v[:, c]) for c in range(2)], axis=1)
        a = np.stack([np.interp(tq, self._t, self._a[:, c]) for c in range(2)], axis=1)
        return p, v, a, np.interp(tq, self._t, self._f)

    # ------------------------------------------------------------------ derived references
    def shifted(self, dt: float) -> Reference:
        """The same reference with every time stamp moved by ``dt`` seconds."""
        dt = float(dt)
        if not math.isfinite(dt):
            raise NonFiniteError(f"Reference.shifted: dt must be finite, got {dt!r}")
        return Reference(self._t + dt, self._p, self._v, self._a, self._f)

    def with_force(self, force: ArrayLike | float) -> Reference:
        """The same path with another normal force: a scalar (N) or an array of shape (k,)."""
        f = np.asarray(force, dtype=float)
        if f.ndim == 0:
            f = np.full(len(self), float(f))
        return Reference(self._t, self._p, self._v, self._a, f)
