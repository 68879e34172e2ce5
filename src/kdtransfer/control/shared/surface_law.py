"""Online estimate of the surface slope under the pen, as CasADi expressions of the tick kernel.

**Model.** In the frame of the surface the controller is told about (x, y in its plane, z the
height along its normal, m) the real surface near the pen is z = h + g·(x, y), with the
gradient g = (g_x, g_y) (m/m: tan of the tilt along x and along y). Its outward unit normal in
the told frame is

    n̂(g) = (−g_x, −g_y, 1) / √(1 + |g|²).

The height h is the contact height of the phase machine (:mod:`.tick_logic`); this module
estimates g. Two measurements, both taken only while the pen presses (in contact, force at or
above the loss floor) and *slides* (in-plane tip speed |v_xy| above ``slide_speed``), with
û = v_xy / |v_xy| the stroke direction and ŵ = (−û_y, û_x) the in-plane direction across it:

* **along the stroke** (kinematics): a tip that stays on the surface moves along its normal at
  ż = g·v_xy, so s_u = ż / |v_xy| measures g·û;
* **across the stroke** (force direction, where a wrist F/T gives the tangential force
  f_t = (f_x, f_y) beside the normal force f_n): kinetic friction acts along the 3-D stroke
  direction t̂ = (û, g·û)/√(1 + (g·û)²) on the surface, so f⊥ = f − (f·t̂) t̂, with
  f = (f_x, f_y, f_n), is along n̂ and s_w = −(f⊥·ŵ) / f⊥_z measures g·ŵ (ŵ ⊥ t̂). Without a
  tangential force (the pressure mat) the slope across the stroke is not observable from a
  straight stroke's contact points: it stays where it was (0, the told surface, after a reset).

**Law** (recursive least squares of each observed component with exponential forgetting over
the distance slid, length constant L = ``slope_track_length``, and the told plane g = 0 as a
prior sample of weight ι₀ L, ι₀ = ``slope_prior``; ι ∈ [0, 1] the information gathered, the
forgetting-weighted distance slid since the last reset in units of L)::

    a = min(1, |v_xy| dt / L),   ι ← ι (1 − a) + a,   k = a / (ι₀ + (1 − ι₀) ι)
    Δ = k [(s_u − g·û) û + c (s_w − g·ŵ) ŵ],   c = 1 with an F/T reading

so g is the distance-weighted mean of the prior and the samples seen, each older one weighted
by (1 − a) per tick: after a reset (ι = 0) the first samples move g by a / ι₀ of their error
instead of lagging from the told plane's 0 over the whole of L (ι₀ = 1: the plain normalised
LMS tracker; ι₀ → 0: the first sample is taken whole, which a noisy first contact at a light
force turns into a false slope), and once informed (ι → 1) k = a, the normalised LMS tracker
k (s_u − g·û) = (dt / L)(ż − g·v_xy). The estimate is a function of the path, not of time,
and a slow pen (where the indentation's own changes dominate ż) moves it little. ι is the
kernel state ``gw``, held when nothing is measured.
    Δ ← Δ · min(1, ṡ_max dt / |Δ|)            (ṡ_max = ``max_slope_rate``, 1/s)
    g ← g + Δ,  then  g ← g · min(1, g_max / |g|)  (g_max = ``max_slope``)

The rate bound bounds how fast the handed-out normal turns (|ṅ| ≤ ṡ_max rad/s for small
slopes), so one bad sample cannot flip the pen; not pressing, not sliding, or moving along the
normal faster than the steepest slope followed explains (|ż| > g_max |v_xy|: a step of the
surface, a shove), g is held.

The kernel measures only while the force reference is steady (changing at most
``steady_force_rate``): a changing force changes the indentation, which ż would take for a
slope.

**What the estimate feeds** (:mod:`.kernel`): the normal-motion task's velocity feed-forward
in contact, ż_ref = g·v_xy (the surface moving along the told normal under the sliding pen is
followed instead of damped); the pen-axis target −n̂(g); the contact-force direction of the
QP's dynamics (the force variable acts along n̂(g), friction along −t̂ of the reference
velocity); the force measured along n̂(g) (f·n̂ with an F/T reading); and the phase machine's
contact height, advanced by g·v_xy dt between its tracking updates, against which contact loss
(``max_sink``) is decided.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca

from kdtransfer.exceptions import ParameterError

#: the settings of :func:`slope_step` (the kernel's ``surface`` group), in order
SURFACE_SETTINGS = (
    "slope_track_length",  # m, L: the estimate forgets over this much sliding
    "max_slope_rate",  # 1/s, ṡ_max
    "max_slope",  # g_max (tan of the steepest tilt followed)
    "slide_speed",  # m/s, slower than this the pen counts as not sliding
    "use_force_direction",  # 1: the F/T tangential force measures the slope across the stroke
    "project_force",  # 1: the force loop tracks f·n̂(g) (with an F/T reading)
    "estimate",  # 1: the estimate is used (0: g stays 0, the told surface)
    "slope_noise",  # σ_g, the estimate's noise floor (shrinkage of what is acted on)
    "map_reference",  # 1: the reference is laid on the estimated plane (reference_map)
    "feed_forward",  # 1: the normal task follows the estimated surface's rise, ż_ref = g·v_xy
    "steady_force_rate",  # N/s: a force reference changing faster holds the estimate
    "slope_prior",  # ι₀: the told plane's weight as a sample, in units of slope_track_length
)


def acted_slope(g: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """The slope the controller acts on: g shrunk by |g|² / (|g|² + σ_g²) (σ_g =
    ``slope_noise``), so an estimate within its noise floor (the tip's kinematic slope also
    holds the indentation's own changes, tens of µm over a stroke's start) is not acted upon,
    while a real tilt is (0.9986 g at 15° with σ_g = 0.01)."""
    g2 = g[0] ** 2 + g[1] ** 2
    return g * (g2 / (g2 + s["slope_noise"] ** 2 + 1e-300))


def reference_map(n: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """(2 × 2) told in-plane coordinates of a drawing's point (x, y) laid on the estimated
    plane through the told origin: the top-left block of the smallest rotation taking ẑ to
    n̂ = (a, b, c), I − [[a², ab], [ab, b²]] / (1 + c) (Rodrigues); the identity unless
    ``map_reference``. On a plane tilted by θ about y a point x of the drawing is at x cos θ
    in told coordinates."""
    a, b, c = n[0], n[1], n[2]
    on = ca.if_else(s["map_reference"] > 0.5, 1.0, 0.0) / (1.0 + c)
    return ca.vertcat(
        ca.horzcat(1.0 - on * a * a, -on * a * b), ca.horzcat(-on * a * b, 1.0 - on * b * b)
    )


def unit_normal(g: ca.SX) -> ca.SX:
    """n̂(g) in the told frame (3,)."""
    return ca.vertcat(-g[0], -g[1], 1.0) / ca.sqrt(1.0 + g[0] ** 2 + g[1] ** 2)


def tangent(g: ca.SX, d: ca.SX) -> ca.SX:
    """The unit tangent of the estimated surface above the in-plane unit direction d (3,)."""
    rise = g[0] * d[0] + g[1] * d[1]
    return ca.vertcat(d[0], d[1], rise) / ca.sqrt(1.0 + rise**2)


def slope_step(
    g: ca.SX,
    info: ca.SX,
    v_s: ca.SX,
    force: ca.SX,
    pressing: ca.SX,
    has_tangential: ca.SX,
    s: Mapping[str, ca.SX],
    dt: ca.SX,
) -> ca.SX:
    """The next (g, ι) (3,: slope estimate (2,) and its information ι) from the current g and
    ι, the tip velocity ``v_s`` (3,, told frame, m/s), the measured force ``force`` =
    (f_x, f_y, f_n) (N, told frame; f_x, f_y ignored unless ``has_tangential``), and
    ``pressing`` (1 while in contact and pressing)."""
    ie = ca.if_else
    vx, vy = v_s[0], v_s[1]
    speed = ca.sqrt(vx**2 + vy**2)
    u = ca.vertcat(vx, vy) / ca.fmax(speed, 1e-9)
    w = ca.vertcat(-u[1], u[0])
    sliding = ca.logic_and(pressing > 0.5, speed > s["slide_speed"])
    # a normal speed no slope within max_slope explains (a step of the surface, a shove) is
    # not a slope measurement
    sliding = ca.logic_and(sliding, ca.fabs(v_s[2]) <= s["max_slope"] * speed)
    e_u = v_s[2] / ca.fmax(speed, 1e-9) - ca.dot(g, u)
    t = tangent(g, u)
    f_perp = force - ca.dot(force, t) * t
    fz = f_perp[2]
    use_f = ca.logic_and(
        ca.logic_and(s["use_force_direction"] > 0.5, has_tangential > 0.5), fz > 1e-3
    )
    s_w = -(f_perp[0] * w[0] + f_perp[1] * w[1]) / ca.fmax(fz, 1e-3)
    e_w = ie(use_f, s_w - ca.dot(g, w), 0.0)
    a = ca.fmin(1.0, speed * dt / s["slope_track_length"])
    info1 = ie(sliding, info * (1.0 - a) + a, info)
    prior = s["slope_prior"]
    k = a / ca.fmax(prior + (1.0 - prior) * info1, 1e-12)  # a / ι₀ after a reset, → a
    delta = k * (e_u * u + e_w * w)
    step_max = s["max_slope_rate"] * dt
    delta = delta * ca.fmin(1.0, step_max / ca.fmax(ca.norm_2(delta), 1e-300))
    g1 = g + ie(sliding, 1.0, 0.0) * delta
    g1 = g1 * ca.fmin(1.0, s["max_slope"] / ca.fmax(ca.norm_2(g1), 1e-300))
    on = s["estimate"] > 0.5
    return ca.vertcat(ie(on, g1, ca.SX.zeros(2)), ie(on, info1, 0.0))


@dataclass(frozen=True)
class SurfaceEstimateSettings:
    """Settings of the slope estimate (module docstring).

    Attributes:
        slope_track_length: m, L of the tracker (the stretch of stroke it averages over).
        max_slope_rate: 1/s, fastest change of g (≈ rad/s of the normal for small tilts).
            With a fresh start (``slope_prior`` < 1) use 1/s: at 2/s the estimate turned the
            pen so fast at the start of a −15° stroke (uphill, the pen stuck, then surging)
            that the arm went past its joint-speed limits.
        max_slope: the steepest slope followed (tan 30° by default).
        slide_speed: m/s, in-plane tip speed below which nothing is measured.
        use_force_direction: measure the slope across the stroke from the F/T tangential force.
            Off by default: only the normal channel of the wrist reading is tared, so on a
            tilted told surface the tangential reading carries the tool's weight (m g sin θ,
            ≈ 1 N on a 19° board), which this measurement would take for a slope; switch it on
            with a gravity-compensated tangential reading.
        project_force: take the force measured along n̂(g) (f·n̂, with an F/T reading) as the
            normal force the force loop tracks, instead of the told normal's component f_n.
        slope_prior: ι₀ in [0, 1], the told plane's weight as a prior sample, in units of
            ``slope_track_length`` (1, the default: the plain LMS tracker from 0; 0: the first
            sample after a reset is taken whole). A fresh start (ι₀ = 0.25 with
            ``max_slope_rate`` = 1) learns an untold tilt sooner but also takes the flat mat's
            start-of-stroke indentation for a slope (up to 0.03 at friction 0.2, whose force
            error it raises by half): README, "Online surface estimation".
        slope_noise: σ_g, the estimate's noise floor: what the controller acts on is the
            estimate shrunk by |g|² / (|g|² + σ_g²) (:func:`acted_slope`).
        steady_force_rate: N/s; while the force reference changes faster, the pen's
            indentation changes with it (0.33 mm at 2 N on the 6 kN/m mat) and ż is no slope
            measurement: the estimate is held (the kernel folds this into ``pressing``).
        feed_forward: in contact, the normal-motion task's velocity reference is the estimated
            surface's rise under the pen, g·v_xy (else 0: damped as a disturbance).
        map_reference: lay the drawing's (x, y) on the estimated plane through the told
            origin (:func:`reference_map`) instead of on the told plane.
        enabled: False: g stays 0 (the controller believes the told surface, as before).
    """

    slope_track_length: float = 0.004
    slope_noise: float = 0.02
    max_slope_rate: float = 2.0
    slope_prior: float = 1.0
    max_slope: float = 0.577
    slide_speed: float = 5e-3
    use_force_direction: bool = False
    project_force: bool = True
    map_reference: bool = False
    feed_forward: bool = True
    steady_force_rate: float = 2.0
    enabled: bool = True

    def __post_init__(self) -> None:
        ranges = {
            "slope_track_length": (1e-5, 10.0),
            "max_slope_rate": (0.0, 100.0),
            "max_slope": (0.0, 2.0),
            "slide_speed": (0.0, 1.0),
            "slope_noise": (0.0, 1.0),
            "steady_force_rate": (0.0, 1e5),
            "slope_prior": (0.0, 1.0),
        }
        for name, (lo, hi) in ranges.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
                raise ParameterError(
                    f"SurfaceEstimateSettings.{name} must be in [{lo}, {hi}], got {value!r}"
                )
        for name in (
            "use_force_direction",
            "project_force",
            "map_reference",
            "feed_forward",
            "enabled",
        ):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(
                    f"SurfaceEstimateSettings.{name} must be True or False, "
                    f"got {getattr(self, name)!r}"
                )

    def values(self) -> dict[str, float]:
        """The kernel's ``surface`` parameter group (:data:`SURFACE_SETTINGS`)."""
        return {
            "slope_track_length": self.slope_track_length,
            "max_slope_rate": self.max_slope_rate,
            "max_slope": self.max_slope,
            "slide_speed": self.slide_speed,
            "use_force_direction": float(self.use_force_direction),
            "project_force": float(self.project_force),
            "estimate": float(self.enabled),
            "slope_noise": self.slope_noise,
            "map_reference": float(self.map_reference),
            "feed_forward": float(self.feed_forward),
            "steady_force_rate": self.steady_force_rate,
            "slope_prior": self.slope_prior,
        }
