"""Without pylsl the library imports and live mode fails with the install command."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer import cli
from kdtransfer.live import LiveTransfer, LiveUnavailableError, load_pylsl
from kdtransfer.pipeline import KinodynamicTransfer


@pytest.fixture()
def no_pylsl(monkeypatch):
    monkeypatch.setitem(sys.modules, "pylsl", None)  # `import pylsl` raises ImportError


def _tiny_model() -> KinodynamicTransfer:
    model = KinodynamicTransfer()
    model.components_ = np.abs(np.random.default_rng(0).normal(size=(16, 3)))
    model.n_synergies_ = 3
    return model


def test_load_pylsl_explains_what_to_install(no_pylsl) -> None:
    with pytest.raises(LiveUnavailableError, match=r"pip install 'kdtransfer\[live\]'"):
        load_pylsl()
    with pytest.raises(LiveUnavailableError, match="pylsl"):
        LiveTransfer(_tiny_model()).run(duration=0.1)


def test_cli_live_without_pylsl(no_pylsl, tmp_path, capsys) -> None:
    session = kd.datasets.pilot_session(0)
    path = (
        KinodynamicTransfer(n_replicates=1, max_synergies=3, rank_rule="vaf")
        .fit(session)
        .save(tmp_path / "m.npz")
    )
    code = cli.main(["live", "--model", str(path), "--no-fingertip"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and "pylsl" in err[-1] and err[-1].startswith("kdtransfer: error:")


def test_live_needs_a_fitted_model() -> None:
    from kdtransfer.exceptions import ParameterError

    with pytest.raises(ParameterError, match="fitted or loaded"):
        LiveTransfer(KinodynamicTransfer())
