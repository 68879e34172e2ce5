"""The mat sums every contact on a cell: two loads closer than one cell pitch share cells."""

from __future__ import annotations

import numpy as np
import pytest

from kdtransfer.sim import MatSpec, cell_forces
from kdtransfer.sim.mat import SimulatedMat, cell_weights

EXACT = MatSpec(noise_rel=0.0, resolution=0.0, threshold=0.0)
# two loads 3 mm apart (less than the 10 mm pitch), both inside cell (8, 5) and sharing its
# four bilinear neighbours
LOADS = [(2.0, 0.001, 0.002), (3.0, 0.004, 0.003)]


def _expected(spec: MatSpec) -> np.ndarray:
    want = np.zeros(spec.shape)
    for fn, x, y in LOADS:
        for i, j, w in cell_weights(spec, x, y):
            want[i, j] += fn * w
    return want


@pytest.mark.parametrize("spread", ["bilinear", "point"])
def test_cell_forces_sums_two_loads_within_one_cell(spread):
    spec = MatSpec(noise_rel=0.0, resolution=0.0, threshold=0.0, spread=spread)
    grid = cell_forces(spec, [(x, y) for _, x, y in LOADS], [f for f, _, _ in LOADS])
    np.testing.assert_allclose(grid, _expected(spec), rtol=0, atol=1e-14)
    assert grid.sum() == pytest.approx(5.0, rel=1e-14)
    if spread == "point":
        assert grid[8, 5] == pytest.approx(5.0, rel=1e-14)


@pytest.mark.parametrize("spread", ["bilinear", "point"])
def test_simulated_mat_sums_two_contacts_within_one_cell(spread):
    """Through the capture path every engine uses (world points, a shifted, rotated surface)."""
    spec = MatSpec(noise_rel=0.0, resolution=0.0, threshold=0.0, spread=spread)
    mat = SimulatedMat(spec, None, -1, -1, 1e-3, 20, np.random.default_rng(0))
    a = np.deg2rad(30.0)
    rot = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    origin = np.array([0.45, 0.0, 0.01])
    contacts = [(fn, *(origin + rot @ [x, y, 0.0]).tolist()) for fn, x, y in LOADS]
    total = mat.capture_contacts(contacts, origin.tolist(), rot.ravel().tolist(), 0.0)
    assert total == pytest.approx(5.0, rel=1e-12)
    np.testing.assert_allclose(mat.frames[0], _expected(spec), rtol=0, atol=1e-12)
    # the same two loads, captured one at a time, add up to the frame of both
    singles = []
    for con in contacts:
        m1 = SimulatedMat(spec, None, -1, -1, 1e-3, 20, np.random.default_rng(0))
        m1.capture_contacts([con], origin.tolist(), rot.ravel().tolist(), 0.0)
        singles.append(m1.frames[0].copy())
    np.testing.assert_allclose(mat.frames[0], singles[0] + singles[1], rtol=0, atol=1e-12)
