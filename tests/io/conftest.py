"""Fixtures shared by the session-file tests: a small pilot session, saved once per module."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import kdtransfer as kd


@pytest.fixture(scope="module")
def session() -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(seed=2, n_weak=2, n_strong=1)


@pytest.fixture(scope="module")
def saved(session, tmp_path_factory) -> Path:
    return kd.io.save_session(session, tmp_path_factory.mktemp("s") / "pilot")


@pytest.fixture
def copy(saved, tmp_path) -> Path:
    """A fresh copy of the saved folder that a test may damage."""
    dst = tmp_path / "copy"
    shutil.copytree(saved, dst)
    return dst
