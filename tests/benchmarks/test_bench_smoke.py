"""Smoke tests: the QP-solver, controller-tick, scaling and run_all benchmark scripts run end to
end on tiny problems, and the pieces they rely on do what the scripts claim (the naive baseline
builds the controller's QP, the reference solutions satisfy the KKT conditions, the generic
arms carry their URDF limits and a reachable tool tip). No timing is asserted."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import kdtransfer as kd
from benchmarks import common, controller_tick, qp_solvers, run_all, scaling
from kdtransfer.robot.generic import TOOL_TIP_FRAME, arm_from_urdf, panda, ur5

TINY = ["--quick", "--reps", "1", "--ticks"]


@pytest.fixture(scope="module")
def gen2_run():
    robot = kd.robot.kinova_gen2()
    q0 = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.001)
    ctrl = common.recording_controller(robot)
    return robot, common.drawing_run(robot, q0, ctrl, force=8.0, duration=0.3, ticks=450)


def test_recorded_sequence_is_what_the_controller_solved(gen2_run):
    robot, run = gen2_run
    assert len(run.qps) >= len(run.states)  # one QP a tick, plus any relaxed re-solves
    assert run.qps.n == 2 * robot.nv + 1 and run.qps.n_eq == robot.nv
    assert "ramp_up" in run.qps.phase  # the run reached the surface
    # the recorded QPs are copies, not views of the controller's buffers
    assert not np.shares_memory(run.qps.H[0], run.qps.H[-1])
    assert not np.array_equal(run.qps.b[0], run.qps.b[-1])


def test_naive_baseline_builds_the_controllers_qp(gen2_run):
    robot, run = gen2_run
    naive = controller_tick.NaiveController(robot)
    for k, (st, sp) in enumerate(zip(run.states, run.setpoints, strict=True)):
        out = naive.step(st, sp)
        ours = run.qps.problem(k)
        for mine, theirs in zip(naive.last_qp[:4], ours[:4], strict=True):
            np.testing.assert_allclose(mine, theirs, rtol=1e-12, atol=1e-12)
        # bounds depend on τ_prev, which both controllers get from their own solver (1e-9)
        for mine, theirs in zip(naive.last_qp[4:], ours[4:], strict=True):
            np.testing.assert_allclose(mine, theirs, atol=1e-6)
        np.testing.assert_allclose(out.tau, run.tau[k], atol=1e-5)


def test_reference_solutions_satisfy_kkt_and_solvers_agree(gen2_run):
    _, run = gen2_run
    seq = common.QPSequence()
    for i in range(0, len(run.qps), 15):
        seq.append(*run.qps.problem(i))
    ref = qp_solvers.reference_solutions(seq)
    assert all(x is not None for x in ref.x)
    assert np.nanmax(ref.kkt_residual) < 1e-9
    for i, x in enumerate(ref.x):
        _, _, A, b, lb, ub = seq.problem(i)
        assert np.abs(A @ x - b).max() < 1e-9
        assert np.all(x >= lb - 1e-9) and np.all(x <= ub + 1e-9)
    variants = qp_solvers.make_variants(seq.n, seq.n_eq, True, ["warm", "daqp direct"])
    assert [v.name for v in variants] == ["proxsuite warm (ours)", "daqp direct"]
    res = qp_solvers.replay_all(seq, variants, reps=1)
    for v in variants:
        assert res[v.name].ok.all()
        err = max(np.abs(x - xr).max() for x, xr in zip(res[v.name].x, ref.x, strict=True))
        assert err < 1e-5, v.name


def test_stressed_gen2_limits_are_tight_around_the_stroke():
    q_start = kd.control.start_posture(kd.robot.kinova_gen2(), xy=(-0.06, 0.0), height=0.003)
    q_end = q_start + np.array([0.0, 0.1, -0.2, 0.0, 0.15, 0.0])
    robot = qp_solvers.stressed_gen2(q_start, q_end)
    lim, nominal = robot.limits, kd.robot.kinova_gen2().limits
    assert robot.within_limits(q_start) and robot.within_limits(q_end)
    span = lim.position_upper - lim.position_lower
    np.testing.assert_allclose(span[[0, 3, 5]], 0.1)
    np.testing.assert_allclose(span[[1, 2, 4]], [0.2, 0.3, 0.25])
    assert np.all(lim.torque[3:] == 3.0) and np.all(lim.torque_rate < nominal.torque_rate)


def test_qp_solvers_script(tmp_path, capsys):
    argv = [*TINY, "120", "--solvers", "warm", "rebuilt", "qpsolvers proxqp", "casadi qpoases"]
    assert qp_solvers.main([*argv, "--out", str(tmp_path)]) == 0
    text = (tmp_path / "qp_solvers-quick.md").read_text()
    for label in ("nominal", "stressed"):
        assert f"{label}: solve time per QP" in text
        assert f"{label}: ratios against the warm-started persistent ProxSuite" in text
    assert "casadi qpoases" in text and "qpsolvers proxqp / warm" in text
    assert "| cpu |" in text and "load average" in text
    assert "stressed: solve time" in capsys.readouterr().out


def test_controller_tick_script(tmp_path):
    argv = [*TINY, "200", "--profile", "3", "--out", str(tmp_path)]
    assert controller_tick.main(argv) == 0
    text = (tmp_path / "controller_tick-quick.md").read_text()
    assert "Tick breakdown of the shipped controller" in text
    assert "naive baseline" in text and "share spent in Python" in text
    targets = text[text.index("Issue 5 targets") : text.index("User tasks (issue 18)")]
    assert targets.count("PASS") + targets.count("MISS") == 3
    users = text[text.index("User tasks (issue 18)") : text.index("Pieces of the tick")]
    assert users.count("PASS") + users.count("MISS") == 3  # per-task cost ×2, compile time
    speed = text[text.index("Tick speed-up (issue 18)") : text.index("cProfile of one replay")]
    assert speed.count("PASS") + speed.count("MISS") == 1
    assert "cProfile of one replay" in text


def test_generic_arms_carry_urdf_limits_and_a_tool_tip():
    p = panda()
    assert (p.nq, p.nv) == (7, 7)
    assert not any("finger" in n for n in p.joint_names)
    lim = p.limits
    assert lim.torque[0] == 87.0 and lim.velocity[4] == 2.61 and lim.position_upper[3] == -0.0698
    assert {e.source.split()[0] for _, q, e in lim.table if q != "torque rate"} == {"URDF", "1.0"}
    u = ur5()
    assert u.nv == 6 and u.limits.torque[3] == 28.0
    # the tip sits tool_length along the parent's +z axis, with the parent's orientation
    for robot, parent, length in ((p, "panda_hand_tcp", 0.07), (u, "tool0", 0.15)):
        q = 0.5 * (robot.limits.position_lower + robot.limits.position_upper)
        tip = robot.frame_pose(q, TOOL_TIP_FRAME)
        flange = robot.frame_pose(q, parent)
        np.testing.assert_allclose(tip.rotation, flange.rotation, atol=1e-12)
        np.testing.assert_allclose(flange.actInv(tip).translation, [0, 0, length], atol=1e-12)
    # the pen's mass is there: gravity torques grow with it
    q = np.array([0.0, -1.0, 1.0, -1.5, -1.5, 0.0])
    assert np.linalg.norm(ur5(tool_mass=0.5).gravity(q)) > np.linalg.norm(ur5(0.0).gravity(q))


def test_generic_arm_rejects_bad_parameters():
    urdf = str(kd.robot.description.robot_file("ur_description", "urdf/ur5_robot.urdf"))
    with pytest.raises(kd.KdTransferError, match=r"\(0, 0.5\]"):
        arm_from_urdf(urdf, "tool0", tool_length=2.0)
    with pytest.raises(kd.KdTransferError, match="valid frames"):
        arm_from_urdf(urdf, "no_such_frame", tool_length=0.1)
    with pytest.raises(kd.KdTransferError, match="valid joints"):
        arm_from_urdf(urdf, "tool0", 0.1, locked_joints=("nope",), locked_positions=(0.0,))
    with pytest.raises(kd.KdTransferError, match="valid"):
        kd.robot.generic.example_arm("iiwa")


def test_dls_ik_reaches_a_vertical_pen_pose():
    arm = ur5()
    surface = kd.control.SurfaceFrame(origin=np.array([0.45, 0.15, 0.0]))
    q = scaling._start(arm, surface, [0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
    pose = arm.tip_pose(q)
    np.testing.assert_allclose(pose.translation, surface.to_world([-0.05, 0.0, 0.003]), atol=1e-9)
    np.testing.assert_allclose(pose.rotation, surface.tool_rotation(0.0), atol=1e-9)
    assert arm.within_limits(q)
    target = pin.SE3(surface.tool_rotation(0.0), np.array([5.0, 0.0, 0.0]))  # out of reach
    with pytest.raises(kd.KdTransferError, match="did not converge"):
        scaling.dls_ik(arm, target, q, iters=50)


def test_scaling_and_run_all_scripts(tmp_path):
    assert run_all.main(["--only", "no_such_script"]) == 2
    assert [run_all.exit_code(r) for r in (None, 0, 3, "| a table |")] == [0, 0, 3, 0]
    assert {"qp_solvers", "controller_tick", "scaling"} <= set(run_all.available())
    argv = ["--only", "scaling", "--pass=--reps 1 --ticks 150", "--out", str(tmp_path)]
    assert run_all.main(argv) == 0
    text = (tmp_path / "scaling-quick.md").read_text()
    for arm in ("Kinova Gen2", "UR5", "Franka Panda"):
        assert arm in text
    assert "Closed-loop MuJoCo real-time factor per arm" in text
    summary = (tmp_path / "run_all.md").read_text()
    assert (
        "| scaling | --quick --reps 1 --ticks 150" in summary and "Tick time against DoF" in summary
    )


def test_selection_tick_script(tmp_path, monkeypatch):
    import benchmarks.common as common

    from benchmarks import selection_tick

    monkeypatch.setattr(common, "RESULTS_DIR", tmp_path)
    report = selection_tick.main(["--quick"])
    text = "".join(report.sections)
    for name in selection_tick.VARIANTS:
        assert name in text
    assert (tmp_path / "selection_tick-quick.md").exists()
