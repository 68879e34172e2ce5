"""Closed-loop safety and honest status off the nominal path (kd.sim.off_nominal episodes).

Every episode runs one seeded :func:`kdtransfer.sim.off_nominal.episode` and checks every
invariant of :mod:`kdtransfer.sim.invariants` on every tick after the first 20 ms. The default
run has 250 episodes: 100 hybrid at 1 kHz, 50 hybrid at 100 Hz, 50 admittance at 100 Hz (MuJoCo)
and 50 hybrid on the Pinocchio spring-contact plant; ``pytest -m soak`` runs 2,000 more. A
failure names its episode (family, seed, case) and prints its parameters and the first failing
tick of each invariant.
"""

from __future__ import annotations

from collections import Counter

import pytest

from kdtransfer.sim import default_robot
from kdtransfer.sim.invariants import check_episode
from kdtransfer.sim.off_nominal import episode, run_episode

DEFAULT = {"hybrid_1khz": 100, "hybrid_100hz": 50, "admittance_100hz": 50, "rigid_1khz": 50}
SOAK = {"hybrid_1khz": 800, "hybrid_100hz": 400, "admittance_100hz": 400, "rigid_1khz": 400}


def _cases(counts: dict[str, int], first: dict[str, int] | None = None) -> list:
    out = []
    for family, n in counts.items():
        start = 0 if first is None else first[family]
        out += [
            pytest.param(family, s, id=episode(family, s).label) for s in range(start, start + n)
        ]
    return out


def _run_and_check(family: str, seed: int, numbers: dict, key: str) -> None:
    robot = default_robot()
    ep = episode(family, seed)
    report = check_episode(run_episode(ep, robot), robot.limits, ep.label)
    tally = numbers.setdefault(f"{key} {family}", {"episodes": 0, "failed": 0, "by": Counter()})
    tally["episodes"] += 1
    tally["failed"] += not report.ok
    tally["by"].update(report.violations.keys())
    assert report.ok, f"{ep.describe()}\n{report.summary()}"


@pytest.mark.parametrize(("family", "seed"), _cases(DEFAULT))
def test_off_nominal_episode(family, seed, reliability_numbers):
    _run_and_check(family, seed, reliability_numbers, "off-nominal")


@pytest.mark.soak
@pytest.mark.parametrize(("family", "seed"), _cases(SOAK, DEFAULT))
def test_off_nominal_soak_episode(family, seed, reliability_numbers):
    _run_and_check(family, seed, reliability_numbers, "off-nominal soak")
