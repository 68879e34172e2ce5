"""Force sources: accuracy against MuJoCo's contact force, noise, delay, seeding, mass errors."""

from __future__ import annotations

import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.exceptions import ParameterError
from kdtransfer.sim import DEFAULT_SENSORS, Scenario, SensorSpec, default_sensor, simulate

STEADY = slice(300, None)  # ticks after the initial touch-down has settled


def press(robot, source, sensor, force=6.0, seed=0, duration=0.6, **fields):
    scn = Scenario.line_drawing(
        duration=duration,
        start_height=0.002,
        settle_time=0.0,
        force_source=source,
        sensor=sensor,
        **fields,
    )
    return simulate(scn, controller=PressStandin(robot, force=force), seed=seed)


@pytest.mark.parametrize("source", ["wrist", "joint_torque"])
def test_noise_free_estimate_matches_the_true_contact_force(robot, source):
    res = press(robot, source, SensorSpec(noise_std=0.0, delay=0.001, bandwidth=None))
    f_true = res.contact_force
    assert f_true[STEADY].min() > 5.5
    # reading at tick i is the force MuJoCo computed at tick i − 1
    err = res.measured_force[STEADY] - np.roll(f_true, 1)[STEADY]
    tol = 1e-3 if source == "wrist" else 5e-3  # N: neglected pen inertia / observer lag
    assert np.abs(err).max() < tol
    # tangential force: the surface's friction on a pen held still is small
    assert np.isfinite(res.measured_tangential[STEADY]).all()


def test_default_noise_levels_show_in_the_readings(robot):
    res = press(robot, "wrist", None)
    noise = res.measured_force[STEADY] - res.contact_force[STEADY]
    assert DEFAULT_SENSORS["wrist"].noise_std == 0.03
    assert 0.02 < noise.std() < 0.04  # white noise 0.03 N per axis, normal axis ≈ world z
    jt = press(robot, "joint_torque", None)
    noise_jt = jt.measured_force[STEADY] - jt.contact_force[STEADY]
    assert 0.005 < noise_jt.std() < 0.5  # 0.05 N·m joint noise, 50 Hz observer, ≈0.5 m levers


def test_readings_are_seeded(robot):
    a = press(robot, "wrist", None, seed=5, duration=0.2)
    b = press(robot, "wrist", None, seed=5, duration=0.2)
    c = press(robot, "wrist", None, seed=6, duration=0.2)
    np.testing.assert_array_equal(a.measured_force, b.measured_force)
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.measured_force, c.measured_force)


@pytest.mark.parametrize("delay_ms", [1, 7])
def test_delay_shifts_the_reading_by_whole_physics_steps(robot, delay_ms):
    # a pressing force oscillating at 5 Hz makes the shift visible
    def force(t):
        return 5.0 + 2.0 * np.sin(2 * np.pi * 5.0 * t)

    scn = Scenario.line_drawing(
        duration=0.6,
        start_height=0.002,
        settle_time=0.0,
        force_source="wrist",
        sensor=SensorSpec(noise_std=0.0, delay=delay_ms * 1e-3),
    )
    res = simulate(scn, controller=PressStandin(robot, force=force))
    f = res.contact_force
    errs = {
        lag: np.abs(res.measured_force[STEADY] - np.roll(f, lag)[STEADY]).max()
        for lag in range(0, 12)
    }
    assert min(errs, key=errs.get) == delay_ms
    assert errs[delay_ms] < 0.02  # what is left is the neglected pen inertia (50 g)
    assert errs[delay_ms + 3] > 3 * errs[delay_ms]


def test_observer_bandwidth_low_passes_the_joint_torque_estimate(robot):
    def force(t):
        return 5.0 + 2.0 * np.sin(2 * np.pi * 20.0 * t)

    amps = {}
    for bw in (5.0, 200.0):
        scn = Scenario.line_drawing(
            duration=0.6,
            start_height=0.002,
            settle_time=0.0,
            force_source="joint_torque",
            sensor=SensorSpec(noise_std=0.0, delay=0.001, bandwidth=bw),
        )
        res = simulate(scn, controller=PressStandin(robot, force=force))
        amps[bw] = np.ptp(res.measured_force[STEADY]) / np.ptp(res.contact_force[STEADY])
    # first-order low-pass at 20 Hz: |H| = 1/√(1 + (20/5)²) ≈ 0.24 and ≈ 0.995 at 200 Hz
    assert amps[5.0] == pytest.approx(0.24, abs=0.05)
    assert amps[200.0] == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("source", ["wrist", "joint_torque"])
def test_unknown_pen_mass_biases_the_estimate_by_its_weight(robot, source):
    res = press(robot, source, SensorSpec(noise_std=0.0, delay=0.001), tool_mass=0.25)
    bias = (res.measured_force[STEADY] - res.contact_force[STEADY]).mean()
    # the 0.2 kg of unmodelled pen weight reads as the surface pulling the pen down
    assert bias == pytest.approx(-0.2 * 9.81, rel=0.02)


def test_mat_source_has_no_tangential_force(robot):
    res = press(robot, "mat", None, duration=0.2)
    assert np.isnan(res.measured_tangential).all()


def test_bad_sensor_parameters_are_rejected():
    with pytest.raises(ParameterError, match="noise_std"):
        SensorSpec(noise_std=-1.0)
    with pytest.raises(ParameterError, match="delay"):
        SensorSpec(delay=float("inf"))
    with pytest.raises(ParameterError, match="bandwidth"):
        SensorSpec(bandwidth=0.0)
    with pytest.raises(ParameterError, match="force_source"):
        default_sensor("camera")
    with pytest.raises(ParameterError, match="force_source"):
        Scenario(force_source="camera")


def test_wrist_reading_in_world_axes_is_the_rotated_force_sensor(robot):
    """The wrist source reads R f_s from the pen body's cfrc_int: MuJoCo's force sensor is that
    vector rotated into the sensor site's frame."""
    import mujoco

    from kdtransfer.control.shared.start_posture import start_posture
    from kdtransfer.sim import build_scene

    scene = build_scene()
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = start_posture(robot, xy=(-0.06, 0.0), height=-0.001)  # pressing
    d.qvel[:] = 0.05
    d.ctrl[:] = 2.0
    for _ in range(3):
        mujoco.mj_step(m, d)
        rot = d.site_xmat[scene.mount_site].reshape(3, 3)
        f_s = d.sensordata[scene.wrist_force_adr : scene.wrist_force_adr + 3]
        np.testing.assert_allclose(d.cfrc_int[scene.pen_body, 3:], rot @ f_s, rtol=0, atol=1e-12)
    assert np.linalg.norm(f_s) > 1.0
