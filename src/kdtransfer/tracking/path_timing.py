"""Time law along a drawn path: speed limit curve, forward/backward passes, a jerk filter.

The motion along the path is s(t), the arc length drawn by time t. It is planned in three steps.

1. **Speed limit curve** (per path sample): ṡ <= v_lim(s) with
   v_lim = min(v̄, v_cap(s), √(a_n / |κ|), v_j(s)) where v̄ is the speed limit, v_cap an optional
   cap (the human's own speed at s, a joint-speed cap), a_n the share of the acceleration limit
   left to the normal (centripetal) acceleration ṡ²κ, and v_j the largest v with
   (κ² + |κ'|) v³ + 3 |κ| a_t v <= j_n (the jerk terms that do not come from s⃛, see below).
   Step 3 averages the motion over a window, so the pen may be a little faster than v_lim at
   a point whose neighbours allow more; the caller checks the sampled result and lowers v_lim
   locally where it must (``retiming._Planner.repair``).
2. **Passes**: on the arc-length grid of each piece (between two stops, at rest at both ends),
   a forward pass v_{i+1} = min(v_lim, √(v_i² + 2 a_t h)) and a backward pass
   v_i = min(v_i, √(v_{i+1}² + 2 a_t h)) give the fastest profile with |s̈| <= a_t: constant
   acceleration (v_{i+1}² − v_i²)/(2h) on each step, which lasts 2h/(v_i + v_{i+1}). Pieces are
   joined by *dwells* at rest of at least T_w (longer where the input itself paused).
3. **Jerk filter**: the result s_u(t) has bounded s̈ but jumps in it. The output is its moving
   average over a window T_w = 2 a_t / j_t, s(t) = (1/T_w) ∫_{t−T_w}^{t} s_u, so that exactly
   ṡ = (s_u(t) − s_u(t − T_w))/T_w, s̈ = (ṡ_u(t) − ṡ_u(t − T_w))/T_w and
   s⃛ = (s̈_u(t) − s̈_u(t − T_w))/T_w: |s̈| <= a_t, |s⃛| <= 2 a_t / T_w = j_t, and ṡ, s̈ are window
   averages, so ṡ stays under the eroded curve of step 1. Over a dwell of T_w centred on a
   stop, ṡ and s̈ vanish exactly at the stop, so a corner is passed at rest with zero
   acceleration. The output is delayed by T_w/2 against s_u and lasts T_w longer.

With a unit-speed path p(s) the pen's velocity is v = T ṡ, its acceleration
a = T s̈ + N κ ṡ² and its jerk j = T (s⃛ − κ² ṡ³) + N (3 κ ṡ s̈ + κ' ṡ³), so with
a_t² + a_n² <= ā² and j_t + j_n <= j̄ the limits ‖v‖ <= v̄, ‖a‖ <= ā and ‖j‖ <= j̄ hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray

V_FLOOR = 1e-4  # m/s, slowest speed the passes accept (a lower cap is infeasible)


@dataclass(frozen=True)
class Budget:
    """The shares of the limits the time law uses (see the module docstring).

    Attributes:
        v_max: speed limit v̄, m/s; a_t, a_n: tangential and normal acceleration, m/s²;
        j_t, j_n: jerk from s⃛ and from the other terms, m/s³.
    """

    v_max: float
    a_t: float
    a_n: float
    j_t: float
    j_n: float

    @property
    def window(self) -> float:
        """T_w = 2 a_t / j_t, s."""
        return 2.0 * self.a_t / self.j_t


def jerk_speed(kappa: FloatArray, dkappa: FloatArray, a_t: float, j_n: float) -> FloatArray:
    """Largest v >= 0 with (κ² + |κ'|) v³ + 3 |κ| a_t v <= j_n (Cardano's root), m/s."""
    c3 = kappa**2 + np.abs(dkappa)
    c1 = 3.0 * np.abs(kappa) * a_t
    out = np.full(kappa.shape, np.inf)
    cubic = c3 > 1e-12
    lin = ~cubic & (c1 > 1e-12)
    out[lin] = j_n / c1[lin]
    # depressed cubic v³ + P v − Q = 0 with P = c1/c3 > = 0, Q = j_n/c3: one real root
    P = c1[cubic] / c3[cubic]
    Q = j_n / c3[cubic]
    r = np.sqrt((Q / 2) ** 2 + (P / 3) ** 3)
    out[cubic] = np.cbrt(Q / 2 + r) + np.cbrt(Q / 2 - r)
    return out


def speed_limit(
    kappa: FloatArray, dkappa: FloatArray, budget: Budget, cap: FloatArray | None
) -> FloatArray:
    """v_lim of step 1 before erosion, m/s."""
    with np.errstate(divide="ignore"):
        v_n = np.sqrt(budget.a_n / np.abs(kappa))
    v = np.minimum(budget.v_max, np.minimum(v_n, jerk_speed(kappa, dkappa, budget.a_t, budget.j_n)))
    return v if cap is None else np.minimum(v, cap)


def passes(v_lim: FloatArray, h: float, a_t: float) -> FloatArray:
    """Fastest profile from rest to rest under ``v_lim`` with |s̈| <= a_t (step 2), m/s."""
    n = v_lim.size
    v = np.minimum(v_lim, np.inf)
    v[0] = v[-1] = 0.0
    two_ah = 2.0 * a_t * h
    vl = v.tolist()
    for i in range(n - 1):
        vl[i + 1] = min(vl[i + 1], math.sqrt(vl[i] ** 2 + two_ah))
    for i in range(n - 1, 0, -1):
        vl[i - 1] = min(vl[i - 1], math.sqrt(vl[i] ** 2 + two_ah))
    return np.array(vl)


@dataclass
class TimeLaw:
    """A piecewise constant-acceleration s_u(t) (knots T, S, V; acceleration A per span) and the
    human time τ_u at the knots (linear in between)."""

    T: FloatArray
    S: FloatArray
    V: FloatArray
    A: FloatArray
    tau: FloatArray

    @classmethod
    def build(
        cls, profiles: list[tuple[FloatArray, FloatArray, FloatArray]], dwells: list[tuple]
    ) -> TimeLaw:
        """Join pieces ``(s, v, τ)`` (s from the piece start, global offset added here) with
        dwells ``(duration, τ_start, τ_end)``: one before, between and after the pieces."""
        T, S, V, tau = [0.0], [0.0], [0.0], [dwells[0][1]]
        t = s0 = 0.0

        def dwell(d: float, ta: float, tb: float) -> None:
            nonlocal t
            tau[-1] = ta
            t += d
            T.append(t)
            S.append(s0)
            V.append(0.0)
            tau.append(tb)

        dwell(*dwells[0])
        for (s, v, ts), dw in zip(profiles, dwells[1:], strict=True):
            h = np.diff(s)
            vm = v[:-1] + v[1:]
            dt = 2.0 * h / np.maximum(vm, 1e-300)
            t_k = t + np.cumsum(dt)
            T.extend(t_k.tolist())
            S.extend((s0 + s[1:]).tolist())
            V.extend(v[1:].tolist())
            tau.extend(ts[1:].tolist())
            t = float(t_k[-1]) if t_k.size else t
            s0 += float(s[-1])
            dwell(*dw)
        Ta, Sa, Va = np.array(T), np.array(S), np.array(V)
        dT = np.diff(Ta)
        A = np.where(dT > 0, np.diff(Va) / np.where(dT > 0, dT, 1.0), 0.0)
        return cls(Ta, Sa, Va, A, np.array(tau))

    @property
    def duration(self) -> float:
        return float(self.T[-1])

    def _span(self, t: FloatArray) -> tuple[NDArray[np.int64], FloatArray]:
        k = np.clip(np.searchsorted(self.T, t, side="right") - 1, 0, self.T.size - 2)
        return k, t - self.T[k]

    def position(self, t: FloatArray) -> FloatArray:
        """s_u(t), m (0 before the start, the end after it)."""
        k, d = self._span(np.clip(t, 0.0, self.duration))
        d = np.minimum(d, np.diff(self.T)[k])
        return self.S[k] + self.V[k] * d + 0.5 * self.A[k] * d**2

    def speed(self, t: FloatArray) -> FloatArray:
        """ṡ_u(t), m/s (0 outside the motion)."""
        inside = (t > 0.0) & (t < self.duration)
        k, d = self._span(np.clip(t, 0.0, self.duration))
        return np.where(inside, self.V[k] + self.A[k] * d, 0.0)

    def integral(self, t: FloatArray) -> FloatArray:
        """∫_0^t s_u, m·s (s_u = 0 before the start, constant after the end)."""
        dT = np.diff(self.T)
        span = self.S[:-1] * dT + self.V[:-1] * dT**2 / 2 + self.A * dT**3 / 6
        cum = np.concatenate([[0.0], np.cumsum(span)])
        tc = np.clip(t, 0.0, self.duration)
        k, d = self._span(tc)
        d = np.minimum(d, dT[k])
        val = cum[k] + self.S[k] * d + self.V[k] * d**2 / 2 + self.A[k] * d**3 / 6
        return val + self.S[-1] * np.maximum(t - self.duration, 0.0)

    def human_time_integral(self, t: FloatArray) -> FloatArray:
        """∫_0^t τ_u (τ_u held at its first value before the start, last after the end)."""
        dT = np.diff(self.T)
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (self.tau[1:] + self.tau[:-1]) * dT)])
        tc = np.clip(t, 0.0, self.duration)
        k, d = self._span(tc)
        d = np.minimum(d, dT[k])
        slope = np.where(
            dT[k] > 0, (self.tau[k + 1] - self.tau[k]) / np.where(dT[k] > 0, dT[k], 1), 0
        )
        val = cum[k] + self.tau[k] * d + slope * d**2 / 2
        return (
            val
            + self.tau[-1] * np.maximum(t - self.duration, 0.0)
            + self.tau[0] * np.minimum(t, 0.0)
        )


def filtered(law: TimeLaw, t: FloatArray, window: float) -> tuple[FloatArray, ...]:
    """(s, ṡ, s̈, τ) of the moving average over ``window`` at output times ``t`` (step 3)."""
    w = window
    s = (law.integral(t) - law.integral(t - w)) / w
    v = (law.position(t) - law.position(t - w)) / w
    a = (law.speed(t) - law.speed(t - w)) / w
    tau = (law.human_time_integral(t) - law.human_time_integral(t - w)) / w
    return s, v, a, tau
