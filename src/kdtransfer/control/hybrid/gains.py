"""Gains of the hybrid controller, with defaults that depend on the control period.

Natural frequencies ω (rad/s) give PD gains Kp = ω², Kd = 2ω (critical damping). At long
periods (100 Hz with zero-order hold) the frequencies are capped at ≈ 0.12/dt so that ω·dt stays
small enough for the sampled loop to remain well damped.
"""

from __future__ import annotations

from dataclasses import dataclass

from kdtransfer.exceptions import ParameterError


@dataclass(frozen=True)
class HybridGains:
    omega_xy: float  # in-plane tracking, rad/s
    omega_axis: float  # pen-axis orientation, rad/s
    omega_posture: float  # posture regularisation, rad/s
    omega_normal: float  # free-space height tracking (approach / lift targets), rad/s
    kc_normal: float  # normal damping in contact, 1/s
    kp_force: float  # force PI proportional gain, N/N
    ki_force: float  # force PI integral gain, 1/s
    force_leak: float  # integral leak, 1/s
    w_xy: float = 1.0
    w_normal: float = 1.0
    w_axis: float = 0.3
    w_posture: float = 1e-3
    w_force: float = 1e-3  # small: under torque saturation the force yields before the motion tasks
    joint_damping_hold: float = 1.5  # N·m·s/rad, joint damping in the safe hold
    # in-plane integral action: Ki = omega_i_xy · Kp (1/s), 0 = PD only; the integral pole sits
    # well below the PD's (Routh: Ki < Kp Kd), so it removes a steady path lag (friction, a
    # heavier arm) over ≈ 1/omega_i_xy s without touching the transient
    omega_i_xy: float = 0.0

    @classmethod
    def for_period(cls, dt: float) -> HybridGains:
        cap = 0.12 / dt
        return cls(
            omega_xy=min(30.0, cap),
            omega_axis=min(20.0, cap),
            omega_posture=min(4.0, cap),
            omega_normal=min(20.0, cap),
            kc_normal=min(20.0, cap),
            kp_force=0.3 if dt <= 2e-3 else 0.15,
            ki_force=8.0 if dt <= 2e-3 else 4.0,
            force_leak=1.0,
            omega_i_xy=min(5.0, min(30.0, cap) / 6.0),
        )

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (value == value and 0.0 <= value < 1e6):  # NaN-safe
                raise ParameterError(f"HybridGains.{name} must be in [0, 1e6), got {value}")
