"""The MuJoCo model of any RobotModel: Pinocchio ≡ MuJoCo, collision shapes, the cache."""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import KdTransferError
from kdtransfer.robot import mujoco_model as mm
from kdtransfer.robot.description import robot_file, robots_share_dir

REL_TOL = 1e-12
N_CONFIGS = 100


def xarm7() -> kd.robot.RobotModel:
    """An arm from a URDF the package has no constructor for (xArm 7, example-robot-data)."""
    return kd.robot.arm_from_urdf(
        str(robot_file("xarm_description", "urdf/xarm7.urdf")),
        "link_eef",
        0.12,
        name="xarm7",
        package_dirs=(str(robots_share_dir()),),
    )


ARMS = {
    "kinova_gen2": kd.robot.kinova_gen2,
    "ur5": kd.robot.ur5,
    "panda": kd.robot.panda,
    "xarm7": xarm7,
}


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request):
    robot = ARMS[request.param]()
    return robot, mm.mujoco_model(robot)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


def test_pinocchio_and_mujoco_agree(arm):
    """Tip pose, M(q) (armature included) and h(q, v) to 1e-12 relative, random q and v."""
    robot, m = arm
    d = mujoco.MjData(m)
    nv = robot.nv
    assert m.nv == nv and m.nu == nv
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "pen_tip")
    full = np.zeros((nv, nv))
    rng = np.random.default_rng(7)
    for _ in range(N_CONFIGS):
        q, v = robot.random_configuration(rng), rng.normal(scale=1.0, size=nv)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, full)
        pose = robot.tip_pose(q)
        assert _rel(d.site_xpos[site], pose.translation) <= REL_TOL
        assert _rel(d.site_xmat[site].reshape(3, 3), pose.rotation) <= REL_TOL
        assert _rel(full, robot.mass_matrix(q)) <= REL_TOL
        assert _rel(d.qfrc_bias, robot.bias(q, v)) <= REL_TOL
    np.testing.assert_array_equal(m.dof_armature, robot.armature)
    np.testing.assert_array_equal(m.dof_damping, robot.damping)
    np.testing.assert_array_equal(m.jnt_range[:, 0], robot.limits.position_lower)
    np.testing.assert_array_equal(m.jnt_range[:, 1], robot.limits.position_upper)
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], robot.limits.torque)


def test_tool_is_its_own_body_with_the_tool_mass(arm):
    robot, m = arm
    pen = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pen")
    assert pen > 0 and m.body_jntnum[pen] == 0  # welded to its link
    expected = robot.pen.mass if robot.pen is not None else robot.tool.inertia.mass
    assert m.body_mass[pen] == pytest.approx(expected, rel=1e-12)
    for name in ("wrist_force", "wrist_torque"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name) >= 0


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_urdf_collision_meshes_are_used(name):
    robot = ARMS[name]()
    m = mm.mujoco_model(robot)
    kinds = {int(t) for t in m.geom_type[m.geom_contype > 0]}
    assert int(mujoco.mjtGeom.mjGEOM_MESH) in kinds
    assert m.nmesh >= 6
    # the base and the first link never collide; every other link has a colliding geom
    for b in range(1, m.nbody):
        geoms = np.flatnonzero(m.geom_bodyid == b)
        name_b = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        if m.body_parentid[b] == 0 or name_b == "pen":
            continue
        depth = 0
        p = b
        while p != 0:
            depth += int(m.body_jntnum[p] > 0)
            p = int(m.body_parentid[p])
        colliding = (m.geom_contype[geoms] > 0).any()
        assert colliding == (depth >= mm.FIRST_COLLIDING_DEPTH), name_b
    assert mm.colliding_geoms(robot) == int(
        ((m.geom_contype == 2) & (m.geom_bodyid != mujoco.mj_name2id(m, 1, "pen"))).sum()
    )


def test_a_robot_model_without_urdf_gets_capsules_and_still_agrees():
    ur5 = kd.robot.ur5()
    bare = kd.robot.RobotModel(
        pin.Model(ur5.model), ur5.tip_frame, ur5.limits, ur5.damping, ur5.friction, name="bare"
    )
    m = mm.mujoco_model(bare)
    assert m.nmesh == 0
    colliding = m.geom_type[m.geom_contype == 2]
    assert (colliding[:-1] == int(mujoco.mjtGeom.mjGEOM_CAPSULE)).all()  # last: the pen tip
    d = mujoco.MjData(m)
    q = bare.random_configuration(np.random.default_rng(0))
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    full = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, full)
    assert _rel(full, bare.mass_matrix(q)) <= REL_TOL
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "pen_tip")
    assert _rel(d.site_xpos[site], bare.tip_pose(q).translation) <= REL_TOL


def test_models_are_cached_outside_the_package(tmp_path, monkeypatch):
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path))
    robot = kd.robot.panda()
    path = mm.robot_file(robot)
    assert path.parent == tmp_path / "mjcf"
    assert path.read_text() == mm.robot_xml_of(robot)
    stamp = path.stat().st_mtime_ns
    os.utime(path, ns=(stamp - 10**9, stamp - 10**9))
    assert mm.robot_file(kd.robot.panda()) == path  # same content, same file, not rewritten
    assert path.stat().st_mtime_ns == stamp - 10**9
    assert mm.robot_file(kd.robot.panda(tool_mass=0.2)) != path


def test_an_unwritable_cache_compiles_from_memory(tmp_path, monkeypatch, caplog):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("")
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(blocker))
    robot = kd.robot.ur5()
    m = mm.mujoco_model(robot)
    assert m.nv == 6 and "cannot write the MJCF cache" in caplog.text


def test_gen2_keeps_its_committed_generator():
    gen2 = kd.robot.kinova_gen2()
    assert mm.robot_xml_of(gen2) == kd.robot.mjcf.robot_xml(gen2)


def test_wrong_input_is_a_kdtransfer_error():
    with pytest.raises(KdTransferError, match="robot must be a kdtransfer RobotModel"):
        mm.robot_xml_of("ur5")  # type: ignore[arg-type]
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    with pytest.raises(KdTransferError, match="nq == nv"):
        mm.generic_robot_xml(
            type("Fake", (), {"model": model, "name": "ball", "arm_inertias": None})()  # type: ignore[arg-type]
        )
