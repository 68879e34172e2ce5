"""The flag laws of :mod:`kdtransfer.control.shared.tick_monitor`, each on both sides of its
threshold."""

from __future__ import annotations

import math

import pytest

from kdtransfer.control.shared import tick_monitor as hn
from kdtransfer.control.shared.tick_monitor import TickMonitor, as_flag, contact_tolerance
from kdtransfer.interface.messages import ContactPhase, ControlFlag

DT = 1e-3
CAP = 15.0
DRAW, APPROACH, RAMP_UP = ContactPhase.DRAW, ContactPhase.APPROACH, ContactPhase.RAMP_UP


def tick(m: TickMonitor, phase=DRAW, f_request=8.0, f=8.0, f_ref=8.0, dist=0.0, speed=0.01,
         accel=0.0, x=0.0, y=0.0, z=0.0, limit=False) -> ControlFlag:  # fmt: skip
    return as_flag(m.flags(phase, f_request, f, f_ref, dist, speed, accel, x, y, z, limit))


def test_nominal_drawing_raises_nothing():
    m = TickMonitor(DT, CAP, 10.0)
    for k in range(3000):
        f = 8.0 + 0.01 * math.sin(k)  # a live sensor never repeats exactly
        assert tick(m, f=f) is ControlFlag.NONE


@pytest.mark.parametrize(("request_n", "flagged"), [(CAP, False), (CAP + 1e-9, True)])
def test_force_capped_exactly_above_the_cap(request_n, flagged):
    m = TickMonitor(DT, CAP, 10.0)
    assert bool(tick(m, f_request=request_n) & ControlFlag.FORCE_CAPPED) is flagged


@pytest.mark.parametrize(
    ("field", "limit"),
    [
        ("speed", hn.CARTESIAN_SPEED_LIMIT_M_S),
        ("accel", hn.CARTESIAN_ACCEL_LIMIT_M_S2),
        ("dist", hn.REFERENCE_DISTANCE_M),
    ],
)
@pytest.mark.parametrize(("scale", "flagged"), [(1.0, False), (1.0 + 1e-9, True)])
def test_reference_infeasible_on_each_limit(field, limit, scale, flagged):
    m = TickMonitor(DT, CAP, 10.0)
    out = tick(m, phase=APPROACH, **{field: limit * scale})
    assert bool(out & ControlFlag.REFERENCE_INFEASIBLE) is flagged


def test_the_cartesian_speed_limit_is_the_gen2_spec():
    from kdtransfer.tracking.limits import GEN2_MAX_LINEAR_SPEED

    assert hn.CARTESIAN_SPEED_LIMIT_M_S == GEN2_MAX_LINEAR_SPEED == 0.2


def test_approach_timeout_after_the_timeout_and_not_before():
    m = TickMonitor(DT, CAP, 0.5)
    flags = [tick(m, phase=APPROACH, f=0.0) for _ in range(600)]
    first = next(i for i, f in enumerate(flags) if f & ControlFlag.APPROACH_TIMEOUT)
    assert first == pytest.approx(500, abs=1)
    tick(m, phase=RAMP_UP)  # contact: the clock restarts
    assert not tick(m, phase=APPROACH, f=0.0) & ControlFlag.APPROACH_TIMEOUT


@pytest.mark.parametrize("kind", ["force", "path", "limit"])
def test_tracking_degraded_only_when_it_lasts(kind):
    bad = {"force": {"f": 8.0 - 2.01}, "path": {"dist": 0.0051}, "limit": {"limit": True}}[kind]
    m = TickMonitor(DT, CAP, 10.0)
    n = round(hn.DEGRADED_AFTER_S / DT)
    flags = [tick(m, **bad, speed=0.0) for _ in range(n + 5)]
    assert not any(f & ControlFlag.TRACKING_DEGRADED for f in flags[: n - 1])
    assert flags[-1] & ControlFlag.TRACKING_DEGRADED
    assert not tick(m, speed=0.0) & ControlFlag.TRACKING_DEGRADED  # recovered


def test_force_error_threshold_is_relative_for_large_forces():
    m = TickMonitor(DT, 50.0, 10.0)
    n = round(hn.DEGRADED_AFTER_S / DT) + 5
    within = [tick(m, f_request=40.0, f=40.0 * 0.76, f_ref=40.0, speed=0.0) for _ in range(n)]
    assert not within[-1] & ControlFlag.TRACKING_DEGRADED  # 24 % of 40 N: within 25 %
    out = [tick(m, f_request=40.0, f=40.0 * 0.74, f_ref=40.0, speed=0.0) for _ in range(n)]
    assert out[-1] & ControlFlag.TRACKING_DEGRADED


@pytest.mark.parametrize(("f", "latched"), [(-hn.NEGATIVE_FORCE_N * 0.99, False), (-0.6, True)])
def test_negative_force_latches_the_sensor_fault(f, latched):
    m = TickMonitor(DT, CAP, 10.0)
    for _ in range(round(hn.IMPLAUSIBLE_AFTER_S / DT) + 2):
        tick(m, f=f)
    assert m.sensor_fault is latched
    assert bool(tick(m) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE) is latched
    m.reset()
    assert not m.sensor_fault


@pytest.mark.parametrize(("depth", "latched"), [(0.99, False), (1.01, True)])
def test_tip_below_the_tolerance_without_force_is_implausible(depth, latched):
    x, y = 0.06, 0.02
    z = -depth * contact_tolerance(x, y)
    m = TickMonitor(DT, CAP, 10.0)
    for _ in range(round(hn.IMPLAUSIBLE_AFTER_S / DT) + 2):
        tick(m, phase=APPROACH, f=0.0, x=x, y=y, z=z)
    assert m.sensor_fault is latched
    m2 = TickMonitor(DT, CAP, 10.0)  # the same depth with contact force is plausible
    for _ in range(50):
        tick(m2, phase=APPROACH, f=5.0, x=x, y=y, z=z)
    assert not m2.sensor_fault


def test_the_tolerance_covers_the_untold_offset_and_tilt():
    r = 0.08
    need = hn.SURFACE_OFFSET_TOL_M + r * math.tan(math.radians(hn.SURFACE_TILT_TOL_DEG))
    assert contact_tolerance(r, 0.0) == pytest.approx(need + hn.SINK_TOL_M)
    assert contact_tolerance(0.0, -r) == contact_tolerance(r, 0.0)


def test_frozen_reading_flags_while_it_lasts_without_latching():
    m = TickMonitor(DT, CAP, 10.0)
    n = round(hn.FROZEN_AFTER_S / DT)
    flags = [tick(m, f=7.5) for _ in range(n + 10)]
    assert not flags[n - 2] & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    assert flags[-1] & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    assert not tick(m, f=7.6) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    assert not m.sensor_fault
    m2 = TickMonitor(DT, CAP, 10.0)  # at rest a constant reading is normal
    assert not any(tick(m2, f=7.5, speed=0.0) for _ in range(n + 10))


def test_tare_removes_a_free_space_offset_and_caps_it():
    m = TickMonitor(DT, CAP, 10.0)
    for _ in range(500):
        m.tare(0.8, APPROACH, 0.05)
    assert m.bias == pytest.approx(0.8, abs=1e-6)
    assert m.tare(8.8, DRAW, -0.001) == pytest.approx(8.0, abs=1e-6)
    small = TickMonitor(DT, CAP, 10.0)  # the pen's inertia and noise: below the dead band
    for _ in range(500):
        small.tare(hn.TARE_DEADBAND_N * 0.9, APPROACH, 0.05)
    assert small.bias == 0.0
    for _ in range(500):
        small.tare(hn.TARE_DEADBAND_N * 1.1, APPROACH, 0.05)
    assert small.bias == pytest.approx(hn.TARE_DEADBAND_N * 1.1, rel=1e-4)
    low = TickMonitor(DT, CAP, 10.0)
    for _ in range(500):
        low.tare(0.8, APPROACH, hn.TARE_HEIGHT_M * 0.99)  # too close to the surface: no tare
    assert low.bias == 0.0
    big = TickMonitor(DT, CAP, 10.0)
    out = big.tare(5.0, APPROACH, 0.05)
    assert big.bias == 0.0 and out == 5.0 and big.tare_outlier
    assert tick(big, phase=APPROACH, f=5.0) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    neg = TickMonitor(DT, CAP, 10.0)
    for _ in range(5000):
        neg.tare(-1.4, APPROACH, 0.05)
        neg.tare(-1.4 - 1.4, APPROACH, 0.05)  # drifting below −MAX_TARE: the bias saturates
    assert neg.bias >= -hn.MAX_TARE_N


def test_chatter_needs_repeated_gaps_within_the_window():
    m = TickMonitor(DT, CAP, 10.0)
    flags = []
    for k in range(1500):
        f = 0.0 if k % 200 < 3 and k > 100 else 8.0 + 1e-3 * k
        flags.append(tick(m, f=f))
    first = next(i for i, f in enumerate(flags) if f & ControlFlag.CONTACT_CHATTER)
    assert first == 600  # the third gap (200, 400, 600) within 0.5 s
    sparse = TickMonitor(DT, CAP, 10.0)
    for k in range(3000):
        f = 0.0 if k % 300 < 3 and k > 100 else 8.0 + 1e-3 * k
        assert not tick(sparse, f=f) & ControlFlag.CONTACT_CHATTER
