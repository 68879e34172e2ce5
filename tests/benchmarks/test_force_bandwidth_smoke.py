"""benchmarks/force_bandwidth.py runs and prints a well-formed table (so it cannot rot)."""

from __future__ import annotations

import numpy as np

from benchmarks import force_bandwidth


def test_fit_sine_recovers_gain_and_phase():
    t = np.linspace(0.0, 2.0, 2001)
    ref = force_bandwidth.fit_sine(t, 6.0 + 2.0 * np.sin(2 * np.pi * 3.0 * t), 3.0)
    out = force_bandwidth.fit_sine(t, 6.0 + 1.0 * np.sin(2 * np.pi * 3.0 * t - 0.5), 3.0)
    assert np.isclose(abs(ref), 2.0)
    assert np.isclose(abs(out) / abs(ref), 0.5) and np.isclose(np.angle(ref) - np.angle(out), 0.5)


def test_quick_table_has_one_row_at_two_hertz():
    table = force_bandwidth.main(["--quick"])
    lines = table.splitlines()
    assert lines[-3].startswith("| frequency (Hz) |") and len(lines) == 5
    cells = [c.strip() for c in lines[-1].strip("|").split("|")]
    assert cells[0] == "2"
    assert abs(float(cells[1])) < 1.0 and 0.0 < float(cells[2]) < 15.0  # dB, degrees
    assert cells[3] == "0"
