"""The controller's CONTACT_CHATTER flag in closed loop: raised where the contact chatters
(a stiff MuJoCo contact at 2 N, many gaps shorter than the loss time), not on the nominal mat."""

from __future__ import annotations

import warnings

import numpy as np

import kdtransfer as kd

CHATTER = int(kd.control.ControlFlag.CONTACT_CHATTER)


def _run(**fields):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scn = kd.sim.Scenario.line_drawing(force=2.0, length=0.04, duration=1.0, **fields)
        return kd.sim.simulate(scn, seed=0)


def test_chatter_on_a_stiff_contact_is_flagged_and_the_nominal_mat_is_not():
    stiff = _run(surface_solimp=(0.9, 0.95, 0.001))  # MuJoCo's default: a hard contact
    flagged = (np.asarray(stiff.flags) & CHATTER) != 0
    assert stiff.metrics["contact_chatter"] >= 3  # the simulation's own count of short gaps
    assert flagged.sum() > 100
    nominal = _run()
    assert nominal.metrics["contact_chatter"] == 0
    assert not ((np.asarray(nominal.flags) & CHATTER) != 0).any()
