"""Random, uncorrelated controller ticks around the drawing posture (for QP checks)."""

from __future__ import annotations

import numpy as np

from kdtransfer.control import RobotState, Setpoint


def random_tick(
    rng: np.random.Generator, q_draw: np.ndarray, k: int
) -> tuple[RobotState, Setpoint]:
    """Tick ``k`` (1 kHz stamps): q within ~0.15 rad of ``q_draw``, random velocity, measured
    and requested force in [0, 12] N, a setpoint anywhere in a 14 cm square."""
    q = q_draw + rng.normal(scale=0.15, size=6)
    v = rng.normal(scale=0.2, size=6)
    force = float(rng.uniform(0.0, 12.0))
    sp = Setpoint(
        p=rng.uniform(-0.07, 0.07, size=2),
        v=rng.normal(scale=0.05, size=2),
        a=rng.normal(scale=0.2, size=2),
        force=float(rng.uniform(0.0, 12.0)),
        t=k * 1e-3,
    )
    return RobotState(q, v, force, None, k * 1e-3), sp
