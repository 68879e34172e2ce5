"""Shared fixtures of the reliability suite and the numbers it reports.

Tests put what they measured (cases tried, faults survived, worst-case margins) into the
session-wide ``reliability_numbers`` dictionary; the terminal summary prints it, and with the
environment variable ``KDT_RELIABILITY_JSON=<path>`` it is also written there as JSON (that is
how the numbers in the README's reliability section were collected).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent
# helpers of this folder (the rigid-contact plant is kdtransfer.sim.rigid_contact)
sys.path.insert(0, str(HERE))

import kdtransfer as kd  # noqa: E402

NUMBERS: dict[str, object] = {}


@pytest.fixture(scope="session")
def reliability_numbers() -> dict[str, object]:
    return NUMBERS


@pytest.fixture(scope="session")
def robot():
    return kd.robot.kinova_gen2()


@pytest.fixture(scope="session")
def q_draw(robot) -> np.ndarray:
    """Pen tip 2 mm above the mat, 5 cm left of its centre, pen perpendicular."""
    return kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.002)


def _plain(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    if not NUMBERS:
        return
    terminalreporter.section("kdtransfer reliability numbers")
    for key in sorted(NUMBERS):
        terminalreporter.write_line(f"{key}: {NUMBERS[key]}")
    out = os.environ.get("KDT_RELIABILITY_JSON")
    if out:
        Path(out).write_text(json.dumps(_plain(NUMBERS), indent=1, sort_keys=True) + "\n")
