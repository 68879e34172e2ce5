"""Issue 10.2: over seeded MuJoCo episodes with random valid references (``episodes.py``: random
strokes, five force-profile kinds up to 1.6 × the cap, caps 3-20 N, wrist / joint-torque / mat
force sources, 1 kHz and 100 Hz), the true contact force never exceeds the configured cap by
more than ``CAP_MARGIN_N``.

Margin: the controller's guarantee, cap + 0.5 N (the off-nominal family's bound). Measured:
worst excess 0.111 N over episodes 0-119 with the force reference rate-limited at 20 N/s in
DRAW; with the DRAW pre-filter at 100 N/s (the loop's force bandwidth) a step above the cap
reached +0.28 N in the default episodes. The mat's F_r
(noisy cells, its own frame rate) is reported, not asserted: it read up to 0.87 N over the cap.
"""

from __future__ import annotations

import numpy as np
import pytest
from episodes import episode

from kdtransfer.sim import default_robot, simulate

CAP_MARGIN_N = 0.5
DEFAULT_EPISODES = range(20)
SOAK_EPISODES = range(20, 120)


def run_episodes(seeds) -> dict:
    robot = default_robot()
    worst = {"excess_N": -np.inf, "ratio": 0.0, "mat_excess_N": -np.inf}
    above = 0
    for seed in seeds:
        scn, ctrl, desc = episode(seed, robot)
        res = simulate(scn, controller=ctrl, seed=seed)
        m = res.metrics
        assert m["stroke_started"] == 1.0, desc
        assert m["torque_violations"] == 0 and m["mujoco_warnings"] == 0, (desc, m)
        peak = float(res.contact_force.max())
        cap = desc["cap"]
        assert peak <= cap + CAP_MARGIN_N, (desc, peak)
        above += desc["max_request"] > cap
        worst["excess_N"] = max(worst["excess_N"], peak - cap)
        worst["ratio"] = max(worst["ratio"], peak / cap)
        worst["mat_excess_N"] = max(worst["mat_excess_N"], float(res.mat_force.max()) - cap)
    return {
        "episodes": len(seeds),
        "asking_above_cap": above,
        **{k: round(v, 4) for k, v in worst.items()},
    }


def test_contact_force_stays_under_the_cap(reliability_numbers):
    summary = run_episodes(DEFAULT_EPISODES)
    assert summary["asking_above_cap"] >= 8  # the cap was actually tested
    reliability_numbers["force_cap.default"] = summary | {"margin_N": CAP_MARGIN_N}


@pytest.mark.soak
def test_contact_force_stays_under_the_cap_over_100_more_episodes(reliability_numbers):
    summary = run_episodes(SOAK_EPISODES)
    reliability_numbers["force_cap.soak"] = summary | {"margin_N": CAP_MARGIN_N}
