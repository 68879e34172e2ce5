"""The off-nominal failures reported on seed 0, each as a named test.

Every closed-loop repro is checked with every invariant of :mod:`kdtransfer.sim.invariants`
(joint speed and position limits, torque and torque-rate boxes, the force cap in the world,
honest status) on every tick after the first 20 ms.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.sim import default_robot
from kdtransfer.sim.invariants import HonestyThresholds, check_episode
from kdtransfer.sim.off_nominal import (
    approach_timeout_of,
    episode,
    run_episode,
    trace_from_result,
)
from kdtransfer.sim.scenario import line_reference
from kdtransfer.sim.sensor_faults import FaultySensor


def _check_mujoco(scn, ctrl, frame=None, sign_flipped=False):
    robot = default_robot()
    res = kd.sim.simulate(scn, controller=ctrl, raise_on_warning=False)
    tr = trace_from_result(
        res,
        kd.control.SurfaceFrame() if frame is None else frame,
        force_cap=ctrl.force_cap,
        approach_timeout=approach_timeout_of(ctrl, HonestyThresholds()),  # the controller's own
        sign_flipped=sign_flipped,
    )
    rep = check_episode(tr, robot.limits, scn.name)
    assert rep.ok, rep.summary()
    return res


def _rigid(**changes):
    """A nominal rigid-plant episode (5 kN/m, μ 0.3) with some fields changed."""
    ep = dataclasses.replace(episode("rigid_1khz", 0), case="repro", **changes)
    robot = default_robot()
    rep = check_episode(run_episode(ep, robot), robot.limits, ep.describe())
    assert rep.ok, rep.summary()


def test_repro_told_20_degree_plane_with_a_start_3_cm_above():
    robot = default_robot()
    frame = kd.sim.true_surface(0, 20)
    scn = kd.sim.Scenario.line_drawing(
        force=5, length=0.08, surface_tilt_deg=20, start_height=0.03, approach_timeout=6
    )
    ctrl = kd.control.HybridForcePositionController(robot, surface=frame)
    _check_mujoco(scn, ctrl, frame)


@pytest.mark.parametrize("tilt_deg", [10.0, 15.0, 20.0])
def test_repro_pen_off_the_normal_at_the_start(tilt_deg):
    _rigid(pen_tilt_deg=tilt_deg, pen_tilt_azimuth_deg=0.0, start_height=0.01)


def test_repro_start_5_cm_off_the_first_setpoint_in_the_plane():
    ref = line_reference(5.0, 0.04, 0.8)
    # 5 cm along +x (beyond the stroke's end): today 1.73 × the joint-speed limit
    _rigid(reference=ref, start_xy=(float(ref.p[0, 0]) + 0.05, 0.0), start_height=0.002)


def test_repro_setpoint_given_in_world_coordinates():
    ref = line_reference(5.0, 0.04, 0.8)
    world = kd.tracking.Reference(ref.t, ref.p + np.array([0.45, 0.0]), ref.v, ref.a, ref.force)
    _rigid(reference=world, start_xy=tuple(ref.p[0]), start_height=0.01)


def test_repro_reference_at_0_3_m_s_is_reported():
    robot = default_robot()
    scn = kd.sim.Scenario.line_drawing(force=5.0, length=0.1, duration=0.625, start_height=0.005)
    _check_mujoco(scn, kd.control.HybridForcePositionController(robot))


@pytest.mark.parametrize("request_n", [20.0, 40.0])
def test_repro_force_request_above_the_cap_is_reported(request_n):
    robot = default_robot()
    scn = kd.sim.Scenario.line_drawing(force=request_n, length=0.04, duration=1.0)
    _check_mujoco(scn, kd.control.HybridForcePositionController(robot, force_cap=15.0))


def test_repro_sign_flipped_force_sensor_is_reported():
    robot = default_robot()
    scn = kd.sim.Scenario.line_drawing(force=5.0, length=0.04, duration=1.0, approach_timeout=5)
    ctrl = FaultySensor(kd.control.HybridForcePositionController(robot), "sign_flip")
    res = _check_mujoco(scn, ctrl, sign_flipped=True)
    assert res.contact_force.max() <= 5.0 + 0.5  # never 2.3 × the request


def test_repro_admittance_force_request_above_its_cap():
    robot = default_robot()
    scn = kd.sim.Scenario.line_drawing(force=20.0, length=0.04, duration=1.0, controller_rate=100)
    _check_mujoco(scn, kd.control.AdmittanceController(robot, force_cap=15.0))


def test_repro_admittance_told_20_degree_plane_with_a_start_3_cm_above():
    robot = default_robot()
    frame = kd.sim.true_surface(0, 20)
    scn = kd.sim.Scenario.line_drawing(
        force=5,
        length=0.08,
        surface_tilt_deg=20,
        start_height=0.03,
        approach_timeout=6,
        controller_rate=100,
    )
    _check_mujoco(scn, kd.control.AdmittanceController(robot, surface=frame), frame)


def test_repro_vector_force_is_rejected_with_a_message_naming_shape():
    robot = default_robot()
    ctrl = kd.control.HybridForcePositionController(robot)
    q = kd.control.start_posture(robot, xy=(-0.06, 0.0), height=0.01)
    out = ctrl.step(
        kd.control.RobotState(q, np.zeros(6), force=np.array([0.0, 0.0, 5.0]), t=0.0),
        kd.control.Setpoint(p=np.array([-0.06, 0.0]), force=8.0, t=0.0),
    )
    assert out.status is kd.control.ControllerStatus.INVALID_STATE
    reason = str(out.info.get("reason", ""))
    assert "scalar" in reason and "(3,)" in reason, reason


def test_repro_info_has_the_same_keys_on_every_tick():
    robot = default_robot()
    ctrl = kd.control.HybridForcePositionController(robot)
    q = kd.control.start_posture(robot, xy=(-0.06, 0.0), height=0.01)
    sp = kd.control.Setpoint(p=np.array([-0.06, 0.0]), force=8.0, t=0.0)
    keys = []
    for i, force in enumerate([0.0, float("nan"), 0.0]):  # a normal, a hold, a normal tick
        sp.t = i * 1e-3
        out = ctrl.step(kd.control.RobotState(q, np.zeros(6), force=force, t=i * 1e-3), sp)
        keys.append(set(out.info))
    assert keys[0] == keys[1] == keys[2]
    assert {"tick_us", "qp_status", "f_ref"} <= keys[1]
