"""The compiled per-tick laws take the same decisions as their Python oracles.

``control/shared/contact_laws.py`` writes the contact-phase machine and the leaky force PI as
CasADi expressions (the tick kernel's, and ``ContactLaws``'s for Python callers);
``ContactPhaseMachine`` and ``LeakyForcePI`` in ``tests/oracles`` are readable references.
Random input sequences that visit every phase (contact found, ramps, draw, loss by low force
and by sinking, search give-up, latched loss, restart) must give the same phase, reference,
flags and PI output at every tick.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from contact_law_oracles import ContactPhaseMachine, LeakyForcePI

from kdtransfer.control.shared.contact_law_function import LAW_STATE, ContactLaws
from kdtransfer.control.shared.contact_laws import (
    PHASE_CODE,
    PHASE_SETTINGS,
    PHASES,
    STATE,
    force_pi_step,
    in_contact,
    phase_step,
)
from kdtransfer.control.shared.phases import PhaseSettings

DT = 1e-3


def _compiled_laws():
    st = {k: ca.SX.sym(k) for k in STATE}
    s = {k: ca.SX.sym(k) for k in PHASE_SETTINGS}
    pi = {k: ca.SX.sym(k) for k in ("kp", "ki", "leak", "cap")}
    f_des, f_meas, h = ca.SX.sym("f_des"), ca.SX.sym("f_meas"), ca.SX.sym("h")
    adv = ca.SX.sym("advance")  # the surface estimate's predicted height change (surface_law)
    new = phase_step(st, f_des, f_meas, h, s, advance=adv)
    u, integral = force_pi_step(
        st["integral"], new["f_ref"], f_meas, in_contact(new["phase"]), pi, s["dt"]
    )
    new["integral"] = integral
    keys = [k for k in STATE if k in new]
    fn = ca.Function(
        "laws",
        [
            ca.vertcat(*st.values()),
            ca.vertcat(*s.values()),
            ca.vertcat(*pi.values()),
            f_des,
            f_meas,
            h,
            adv,
        ],
        [ca.vertcat(*(new[k] for k in keys)), u],
    )
    return fn, keys


def _sequence(rng, n):
    """Force requests switching on and off, a measured force that follows with noise, drops
    out or overshoots, and a height that descends, sinks or stays."""
    f_des = np.where((np.arange(n) // rng.integers(150, 400)) % 3 == 2, 0.0, rng.uniform(0.2, 9))
    f_meas = np.zeros(n)
    h = np.zeros(n)
    level, height, dropout = 0.0, 0.01, 0
    for k in range(n):
        mode = rng.random()
        if mode < 0.001:
            dropout = int(rng.integers(10, 60))  # the force drops out (contact lost)
        elif mode < 0.02:
            level = f_des[k] * rng.uniform(0.5, 1.5)
        elif height <= 0.0:
            level += 0.02 * (f_des[k] - level)
        height = max(height - 1e-5, -0.002) if mode > 0.0005 else -0.04 * rng.random()
        pressed = height <= 0.0 and dropout == 0
        f_meas[k] = max(level + 0.05 * rng.normal(), 0.0) if pressed else 0.01 * rng.normal()
        dropout = max(dropout - 1, 0)
        h[k] = height
    return f_des, f_meas, h


@pytest.mark.parametrize("seed", range(6))
def test_compiled_laws_equal_the_python_references(seed):
    rng = np.random.default_rng(seed)
    settings = PhaseSettings(
        debounce=int(rng.integers(1, 8)), loss_time=float(rng.uniform(0, 0.03))
    )
    ref = ContactPhaseMachine(settings, DT)
    ref_pi = LeakyForcePI(0.3, 8.0, 1.0, 15.0, DT)
    fn, keys = _compiled_laws()
    s_vec = [getattr(settings, k) if k != "dt" else DT for k in PHASE_SETTINGS]
    pi_vec = [0.3, 8.0, 1.0, 15.0]
    state = np.zeros(len(STATE))
    seen = set()
    lost_ticks = 0
    f_des, f_meas, h = _sequence(rng, 8000)
    # odd seeds: the surface under the pen moves by a slope × in-plane step each tick
    slope_step = rng.uniform(-3e-5, 3e-5, len(h)) if seed % 2 else np.zeros(len(h))
    for k in range(len(h)):
        fd = min(float(f_des[k]), 15.0)
        adv = float(slope_step[k])
        phase = ref.update(fd, float(f_meas[k]), float(h[k]), adv)
        u_ref = ref_pi.step(ref.f_ref, float(f_meas[k]), active=ref.in_contact)
        out, u = fn(state, s_vec, pi_vec, fd, f_meas[k], h[k], adv)
        out = np.asarray(out).ravel()
        new = dict(zip(keys, out, strict=True))
        assert PHASES[int(new["phase"])] is phase, k
        assert new["f_ref"] == pytest.approx(ref.f_ref, abs=1e-12), k
        assert bool(new["lost"]) is ref.lost, k
        assert float(u) == pytest.approx(u_ref, abs=1e-12), k
        assert new["integral"] == pytest.approx(ref_pi.integral, abs=1e-12), k
        if ref.contact_height is not None:
            assert new["has_contact_height"] == 1.0
            assert new["contact_height"] == pytest.approx(ref.contact_height, abs=0), k
        for i, name in enumerate(STATE):
            if name in new:
                state[i] = new[name]
        seen.add(phase)
        lost_ticks += ref.lost
    assert seen == set(PHASE_CODE), seen  # every phase was visited
    assert lost_ticks > 0  # and the latched loss


@pytest.mark.parametrize("seed", range(3))
def test_contact_laws_class_equals_the_python_references_bit_for_bit(seed):
    """The Python callers' compiled law function: the same phase, reference, contact height,
    loss flag, PI output and integral as the oracles, exactly (no fused multiply-add)."""
    rng = np.random.default_rng(100 + seed)
    settings = PhaseSettings(
        debounce=int(rng.integers(1, 8)), loss_time=float(rng.uniform(0, 0.03))
    )
    gains = (0.3, 8.0, 1.0, 15.0)
    ref, ref_pi = ContactPhaseMachine(settings, DT), LeakyForcePI(*gains, DT)
    laws = ContactLaws(settings, DT, *gains)
    assert len(LAW_STATE) == 8
    f_des, f_meas, h = _sequence(rng, 6000)
    rise = rng.normal(0.0, 2e-5, len(h))  # the surface's predicted rise under the pen, m/tick
    seen = set()
    for k in range(len(h)):
        fd, fm, hk = min(float(f_des[k]), 15.0), float(f_meas[k]), float(h[k])
        phase = ref.update(fd, fm, hk, float(rise[k]))
        u_ref = ref_pi.step(ref.f_ref, fm, active=ref.in_contact)
        assert laws.update(fd, fm, hk, float(rise[k])) is phase, k
        assert laws.phase is phase and laws.in_contact == ref.in_contact, k
        assert laws.f_ref == ref.f_ref, k
        assert laws.contact_height == ref.contact_height, k
        assert laws.lift_height == ref.lift_height, k
        assert laws.lost is ref.lost, k
        assert laws.u == u_ref and laws.integral == ref_pi.integral, k
        seen.add(phase)
    assert seen == set(PHASE_CODE), seen
    laws.reset()
    assert (laws.phase, laws.f_ref, laws.contact_height, laws.lost, laws.integral) == (
        PHASES[0],
        0.0,
        None,
        False,
        0.0,
    )


def test_contact_laws_reject_bad_gains_by_name():
    from kdtransfer.exceptions import ParameterError

    with pytest.raises(ParameterError, match="ki_force"):
        ContactLaws(PhaseSettings(), DT, ki=-1.0)
    with pytest.raises(ParameterError, match="force_cap"):
        ContactLaws(PhaseSettings(), DT, f_cap=0.0)
