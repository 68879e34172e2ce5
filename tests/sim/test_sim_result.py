"""TickLog trimming and zero-order hold of the controller's quantities."""

from __future__ import annotations

import numpy as np

from kdtransfer.interface.messages import ContactPhase, ControllerStatus
from kdtransfer.sim import TickLog
from kdtransfer.sim.result import PHASE_CODE, STATUS_CODE


def test_finish_trims_and_holds_controller_quantities_between_its_ticks():
    log = TickLog(50, 6)
    log.t[:] = np.arange(50) * 1e-3
    ticks = np.arange(0, 50, 10)
    log.ctrl_tick[ticks] = True
    for k in ticks:
        log.tau[k] = k
        log.setpoint_force[k] = k / 10
        log.status[k] = STATUS_CODE[ControllerStatus.OK if k < 20 else ControllerStatus.SAFE_HOLD]
        log.phase[k] = PHASE_CODE[ContactPhase.DRAW]
    log.q[:, 0] = np.arange(50)  # a physics quantity: never held
    out = log.finish(35)
    assert out["t"].shape == (35,) and out["tau"].shape == (35, 6)
    np.testing.assert_array_equal(out["tau"][:, 0], np.repeat([0, 10, 20, 30], 10)[:35])
    np.testing.assert_array_equal(out["setpoint_force"], np.repeat([0, 1, 2, 3], 10)[:35])
    assert out["status"][25] == STATUS_CODE[ControllerStatus.SAFE_HOLD]
    np.testing.assert_array_equal(out["q"][:, 0], np.arange(35))
    assert np.shares_memory(out["q"], log.q)  # trimmed without copying
