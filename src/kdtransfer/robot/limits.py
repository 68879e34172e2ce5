"""Kinova Gen2 j2s6s200 limits, every number with its unit and source.

Torque limits used for safety come from Kinova's actuator specification sheets, not the URDF:
the URDF's ``effort`` values (40/80/40/20/20/20 N·m) exceed what the actuators deliver. The
controller and the simulator's actuators use ``torque_safety = TORQUE_SAFETY_MARGIN × peak``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kdtransfer.interface.arrays import FloatArray

# Actuator sheets (Kinova "KA-75+" and "KA-58" actuator specifications): peak torque, N·m.
KA75_PEAK_TORQUE_NM = 30.5  # joints 1-3
KA58_PEAK_TORQUE_NM = 6.8  # joints 4-6
# Fraction of the peak torque the controller may command (margin for model error and ripple).
TORQUE_SAFETY_MARGIN = 0.85
# Joint speed limits, Kinova Gen2 user guide and URDF <limit velocity>: 36°/s and 48°/s.
SPEED_J1_3_RAD_S = float(np.deg2rad(36.0))  # 0.6283 rad/s
SPEED_J4_6_RAD_S = float(np.deg2rad(48.0))  # 0.8378 rad/s
# Maximum torque rate the controller may command per second, N·m/s (our choice: full safety
# range in 0.1 s for joints 1-3 and 4-6; keeps commands smooth for the 1 kHz actuator loop).
TORQUE_RATE_J1_3_NM_S = 1000.0
TORQUE_RATE_J4_6_NM_S = 250.0


@dataclass(frozen=True)
class LimitEntry:
    """One limit value with its unit and where it came from."""

    value: float
    unit: str
    source: str


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limit vectors (length nv) and the provenance table behind them.

    Attributes:
        position_lower, position_upper: rad.
        velocity: rad/s (symmetric).
        torque: N·m (symmetric) — the *safety* limit the controller must respect.
        torque_peak: N·m, actuator sheet peaks.
        torque_rate: N·m/s.
        urdf_effort: N·m, the URDF values, kept for reference only.
        table: provenance, one row per (joint, quantity).
    """

    position_lower: FloatArray
    position_upper: FloatArray
    velocity: FloatArray
    torque: FloatArray
    torque_peak: FloatArray
    torque_rate: FloatArray
    urdf_effort: FloatArray
    table: tuple[tuple[str, str, LimitEntry], ...]

    def as_markdown(self) -> str:
        """The provenance table as Markdown."""
        lines = ["| joint | quantity | value | unit | source |", "|---|---|---|---|---|"]
        for joint, qty, e in self.table:
            lines.append(f"| {joint} | {qty} | {e.value:.4g} | {e.unit} | {e.source} |")
        return "\n".join(lines)


def gen2_limits(
    joint_names: list[str], position_lower: FloatArray, position_upper: FloatArray, urdf_effort
) -> JointLimits:
    """Build the limits table for the six Gen2 joints.

    ``position_lower``/``position_upper`` are the URDF's ``<limit lower/upper>`` (the three
    continuous joints are given ±2π there, which we keep so that nq = nv = 6).
    """
    n = len(joint_names)
    if n != 6:
        raise ValueError(f"the Gen2 j2s6s200 has 6 joints, got {n}")
    peak = np.array([KA75_PEAK_TORQUE_NM] * 3 + [KA58_PEAK_TORQUE_NM] * 3)
    vel = np.array([SPEED_J1_3_RAD_S] * 3 + [SPEED_J4_6_RAD_S] * 3)
    rate = np.array([TORQUE_RATE_J1_3_NM_S] * 3 + [TORQUE_RATE_J4_6_NM_S] * 3)
    torque = TORQUE_SAFETY_MARGIN * peak
    rows: list[tuple[str, str, LimitEntry]] = []
    for i, name in enumerate(joint_names):
        sheet = "KA-75+" if i < 3 else "KA-58"
        rows += [
            (name, "position lower", LimitEntry(float(position_lower[i]), "rad", "URDF <limit>")),
            (name, "position upper", LimitEntry(float(position_upper[i]), "rad", "URDF <limit>")),
            (
                name,
                "velocity",
                LimitEntry(float(vel[i]), "rad/s", "Kinova Gen2 spec 36°/s (1-3), 48°/s (4-6)"),
            ),
            (name, "torque peak", LimitEntry(float(peak[i]), "N·m", f"Kinova {sheet} sheet")),
            (
                name,
                "torque safety",
                LimitEntry(float(torque[i]), "N·m", f"{TORQUE_SAFETY_MARGIN} × {sheet} peak"),
            ),
            (name, "torque rate", LimitEntry(float(rate[i]), "N·m/s", "kdtransfer choice")),
            (name, "URDF effort", LimitEntry(float(urdf_effort[i]), "N·m", "URDF (not used)")),
        ]
    return JointLimits(
        position_lower=np.asarray(position_lower, dtype=float).copy(),
        position_upper=np.asarray(position_upper, dtype=float).copy(),
        velocity=vel,
        torque=torque,
        torque_peak=peak,
        torque_rate=rate,
        urdf_effort=np.asarray(urdf_effort, dtype=float).copy(),
        table=tuple(rows),
    )
