"""The bit-identity tool of the tick benchmarks: its text form of ``info`` tells types and
values apart exactly, and ``compare`` fails on any difference but the documented ones."""

from __future__ import annotations

import numpy as np

from benchmarks import tick_bitcheck as tb
from kdtransfer.interface.messages import ContactPhase


def test_info_text_tells_types_values_and_order_apart():
    base = {"a": 1.0, "b": [1.0, 2.0], "c": {"x": 0.0}, "phase": ContactPhase.DRAW, "tick_us": 3.0}
    text = tb.info_text(base)
    assert "tick_us" not in text  # a timer
    for other in (
        {**base, "a": np.float64(1.0)},  # same value, another type
        {**base, "a": 1},
        {**base, "b": (1.0, 2.0)},
        {**base, "b": [1.0, 2.0 + 1e-16 * 4]},
        {**base, "c": {"x": -0.0}},
        {**base, "phase": ContactPhase.RAMP_UP},
        {"b": base["b"], "a": 1.0, "c": base["c"], "phase": base["phase"]},  # order
    ):
        assert tb.info_text(other) != text, other
    assert tb.info_text({**base, "tick_us": 4.0, "qp_force": 9.0}) == text


def _save(path, **arrays):
    np.savez(path, **arrays)
    return str(path)


def test_compare_fails_on_a_changed_array_and_passes_the_documented_tolerances(tmp_path):
    tau = np.arange(12.0).reshape(2, 6)
    ref = {"x": tau, "x_status": np.array(["OK", "OK"]), "x_qp_force": np.array([1.0, np.nan])}
    ref["x_iterations"] = np.array([0.0, 3.0])
    a = _save(tmp_path / "a.npz", **ref)
    assert tb.compare(a, a) == 0
    same = _save(tmp_path / "same.npz", **{**ref, "x_iterations": np.array([0.0, 9.0])})
    assert tb.compare(a, same) == 0  # iteration counts are reported only
    close = _save(tmp_path / "close.npz", **{**ref, "x_qp_force": np.array([1.0 + 1e-12, np.nan])})
    assert tb.compare(a, close) == 0
    bumped = tau.copy()
    bumped[1, 3] = np.nextafter(bumped[1, 3], np.inf)
    for changed in (
        {**ref, "x": bumped},
        {**ref, "x_status": np.array(["OK", "SAFE_HOLD"])},
        {**ref, "x_qp_force": np.array([1.0 + 1e-6, np.nan])},
        {**ref, "x_qp_force": np.array([1.0, 0.0])},
        {k: v for k, v in ref.items() if k != "x_status"},
    ):
        b = _save(tmp_path / "b.npz", **changed)
        assert tb.compare(a, b) == 1, changed
