from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parent.parent / "oracles"))  # readable law oracles

import kdtransfer as kd


@pytest.fixture(scope="session")
def robot():
    return kd.robot.kinova_gen2()


@pytest.fixture(scope="session")
def q_draw(robot):
    return kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.002)
