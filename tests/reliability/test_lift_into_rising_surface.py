"""A contact lost on a steep untold tilt: the lifting pen meets the rising surface again.

On a −22.5° untold tilt at friction 0.23 the 12 cm, 8 N stroke loses contact about a third of
the way and lifts, while the in-plane reference runs on uphill; the surface catches the pen in
LIFT. Out of contact a force above the cap is turned into a lift (``a_escape``), so the press
stays near the cap (21.6 N for a 15 N cap without it)."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.sim.result import PHASE_CODE


@pytest.mark.slow
def test_a_surface_met_while_lifting_is_not_pressed_far_past_the_cap():
    scn = kd.sim.Scenario.line_drawing(8.0, friction=0.2285714285714286, surface_tilt_deg=-22.5)
    res = kd.sim.simulate(scn)
    lift = np.asarray(res.phase) == PHASE_CODE[kd.control.ContactPhase.LIFT]
    f_lift = np.nan_to_num(np.asarray(res.measured_force)[lift])
    assert f_lift.max() > 15.0  # the case happens: the surface presses the lifting pen
    assert f_lift.max() <= 15.0 + 2.0
