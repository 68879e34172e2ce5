"""Scene building: every perturbation lands in the compiled model and the scene steps cleanly."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import ParameterError
from kdtransfer.robot.mjcf import PEN_FRICTION
from kdtransfer.sim import Scenario, build_scene, simulate, true_surface


def top_centre(scene):
    d = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, d)
    g = scene.surface_geom
    rot = d.geom_xmat[g].reshape(3, 3)
    half = scene.model.geom_size[g, 2]
    return d.geom_xpos[g] + half * rot[:, 2], rot


def test_nominal_scene_matches_the_controllers_surface_frame():
    scene = build_scene()
    top, rot = top_centre(scene)
    np.testing.assert_allclose(top, [0.45, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-12)
    assert scene.model.geom_friction[scene.tip_geom, 0] == PEN_FRICTION
    assert scene.pen_mass == pytest.approx(0.05)


@pytest.mark.parametrize("offset, tilt", [(0.005, 0.0), (-0.005, 0.0), (0.003, 5.0), (0.0, -8.0)])
def test_offset_moves_along_the_tilted_normal(offset, tilt):
    scene = build_scene(surface_offset=offset, surface_tilt_deg=tilt)
    top, rot = top_centre(scene)
    expected = true_surface(offset, tilt)
    np.testing.assert_allclose(top, expected.origin, atol=1e-12)
    np.testing.assert_allclose(rot[:, 2], expected.normal, atol=1e-12)
    assert np.dot(expected.normal, [0, 0, 1]) == pytest.approx(np.cos(np.deg2rad(tilt)))
    assert np.dot(expected.origin - [0.45, 0, 0], expected.normal) == pytest.approx(offset)


def test_contact_parameters_and_masses_reach_the_model():
    scene = build_scene(
        friction=0.55,
        surface_stiffness=(0.01, 0.7),
        tool_mass=0.2,
        arm_mass_scale=1.2,
        surface_solimp=(0.8, 0.9, 0.003),
    )
    m, nominal = scene.model, build_scene().model
    for g in (scene.tip_geom, scene.surface_geom):
        assert m.geom_friction[g, 0] == 0.55
        np.testing.assert_array_equal(m.geom_solref[g], [0.01, 0.7])
        np.testing.assert_array_equal(m.geom_solimp[g][:3], [0.8, 0.9, 0.003])
    assert m.body_mass[scene.pen_body] == pytest.approx(0.2)
    np.testing.assert_allclose(
        m.body_inertia[scene.pen_body], nominal.body_inertia[scene.pen_body] * 4.0, rtol=1e-12
    )
    link1 = m.body("j2s6s200_link_1").id
    assert m.body_mass[link1] == pytest.approx(1.2 * nominal.body_mass[link1])
    assert m.body_subtreemass[0] > nominal.body_subtreemass[0]  # mj_setConst re-ran
    d = mujoco.MjData(m)
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert not any(w.number for w in d.warning)


def test_pen_collides_only_with_the_drawing_surface(robot):
    scene = build_scene(surface_offset=-0.01)
    m = scene.model
    d = mujoco.MjData(m)
    table = m.geom("table").id
    mujoco.mj_forward(m, d)
    table_top = d.geom_xpos[table][2] + m.geom_size[table, 2]
    # the pen tip inside the table (the surface removed, or tilted away): no contact at all
    scene.remove_surface()
    d.qpos[:] = start_posture(robot, xy=(-0.06, 0.0), height=table_top - 0.002)
    mujoco.mj_forward(m, d)
    assert d.site_xpos[scene.tip_site][2] < table_top - 0.0019
    assert [c for c in d.contact if scene.tip_geom in (c.geom1, c.geom2)] == []
    # with the surface in place, the pen touches it and only it
    scene = build_scene(surface_offset=-0.01)
    d = mujoco.MjData(scene.model)
    d.qpos[:] = start_posture(robot, xy=(-0.06, 0.0), height=-0.0101)
    mujoco.mj_forward(scene.model, d)
    pen = [c for c in d.contact if scene.tip_geom in (c.geom1, c.geom2)]
    assert len(pen) == 1 and scene.surface_geom in (pen[0].geom1, pen[0].geom2)


def test_removing_and_moving_the_surface_edits_the_model():
    scene = build_scene()
    scene.move_surface(0.004)
    top, _ = top_centre(scene)
    assert top[2] == pytest.approx(0.004)
    scene.remove_surface()
    assert scene.model.geom_contype[scene.surface_geom] == 0
    assert scene.model.geom_conaffinity[scene.surface_geom] == 0


def test_too_stiff_a_surface_is_rejected():
    with pytest.raises(ParameterError, match="time constant"):
        build_scene(surface_stiffness=(0.001, 1.0))


@pytest.mark.parametrize(
    "fields, lo, hi",
    [
        ({}, 0.8e-3, 1.6e-3),  # the MJCF's compliant pen tip: ≈ 1.2 mm at 6 N
        ({"surface_stiffness": (0.005, 1.0)}, 0.5e-3, 1.0e-3),
        ({"surface_solimp": (0.9, 0.95, 0.001)}, 0.1e-3, 0.3e-3),  # MuJoCo's default: stiff
    ],
)
def test_contact_depth_at_the_drawing_posture(robot, fields, lo, hi):
    scn = Scenario.line_drawing(duration=0.6, start_height=0.002, settle_time=0.0, **fields)
    res = simulate(scn, controller=PressStandin(robot, force=6.0))
    steady = res.t > 0.4
    assert res.contact_force[steady].mean() > 5.0
    assert lo < -res.height[steady].mean() < hi


def _pressed(robot, offset=0.0, tilt=0.0, depth=0.001, xy=(-0.06, 0.0)):
    """A scene and MjData with the pen tip ``depth`` m into the (offset, tilted) surface."""
    scene = build_scene(surface_offset=offset, surface_tilt_deg=tilt)
    d = mujoco.MjData(scene.model)
    surf = true_surface(offset, tilt)
    q = start_posture(robot, surf, xy=xy, height=-depth)
    d.qpos[:] = q
    d.qvel[:] = 0.01 * np.arange(1, 7)  # sliding a little: friction forces too
    mujoco.mj_forward(scene.model, d)
    return scene, d


@pytest.mark.parametrize("offset, tilt", [(0.0, 0.0), (0.004, 6.0), (-0.003, -4.0)])
def test_pen_contact_sensor_is_the_summed_contact_force_on_the_pen(robot, offset, tilt):
    """MuJoCo's netforce contact sensor = Σ frameᵀ·mj_contactForce over the pen/surface
    contacts, signed as the force on the pen, bit for bit."""
    scene, d = _pressed(robot, offset, tilt)
    m = scene.model
    f6 = np.zeros(6)
    want = np.zeros(3)
    for k in range(d.ncon):
        g1, g2 = d.contact.geom[k]
        if {g1, g2} != {scene.tip_geom, scene.surface_geom}:
            continue
        mujoco.mj_contactForce(m, d, k, f6)
        sign = -1.0 if g1 == scene.tip_geom else 1.0  # MuJoCo's force acts on geom2
        want += sign * (d.contact.frame[k].reshape(3, 3).T @ f6[:3])
    got = d.sensordata[scene.pen_contact_adr : scene.pen_contact_adr + 3]
    np.testing.assert_array_equal(got, want)
    assert got @ true_surface(offset, tilt).normal > 1.0  # pushes the pen out of the surface
    scene.remove_surface()
    mujoco.mj_forward(m, d)
    assert not d.sensordata[scene.pen_contact_adr : scene.pen_contact_adr + 3].any()


def test_geoms_taken_out_of_collision_cannot_touch_anything():
    """Link 1 turns about the vertical: its capsule's height never changes; the floor is out of
    every link's reach (checked on random postures and by the reach bound)."""
    m = build_scene().model
    d = mujoco.MjData(m)
    links = [m.geom(f"j2s6s200_link_{j}_geom").id for j in range(1, 7)]
    floor = m.geom("floor").id
    assert m.geom_contype[links[0]] == m.geom_conaffinity[links[0]] == 0
    assert m.geom_contype[floor] == m.geom_conaffinity[floor] == 0
    assert all(m.geom_contype[g] == 2 for g in links[1:])  # links 2-6 still collide
    floor_z = m.geom_pos[floor][2]
    rng = np.random.default_rng(1)
    lowest, spans = np.inf, set()
    for _ in range(3000):
        d.qpos[:] = rng.uniform(m.jnt_range[:, 0], m.jnt_range[:, 1])
        mujoco.mj_kinematics(m, d)
        for g in links:
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2] * m.geom_size[g, 1]
            ends = (d.geom_xpos[g] + axis)[2], (d.geom_xpos[g] - axis)[2]
            low = min(ends) - m.geom_size[g, 0]
            lowest = min(lowest, low)
            if g == links[0]:
                spans.add((round(low, 9), round(max(ends) + m.geom_size[g, 0], 9)))
    assert spans == {(0.11175, 0.3205)}  # link 1: z = 0.112-0.321 m in every posture
    assert lowest > floor_z + 0.1
    # the bound: shoulder height minus the link lengths and the last capsule's radius
    shoulder = d.xpos[m.body("j2s6s200_link_2").id][2]
    reach = sum(2 * m.geom_size[g, 1] for g in links[1:]) + m.geom_size[links[-1], 0]
    assert shoulder - reach > floor_z


def test_cg_solver_gives_newtons_contact_force(robot):
    """The scene's CG solver minimises the same cost as MuJoCo's default Newton solver."""
    scn = Scenario.line_drawing(duration=0.3, start_height=0.002, settle_time=0.0)
    cg = simulate(scn, controller=PressStandin(robot, force=6.0, feedback=0.3))
    assert build_scene().model.opt.solver == mujoco.mjtSolver.mjSOL_CG
    import kdtransfer.sim.runner as runner

    def newton_scene(*args, **kwargs):
        scene = build_scene(*args, **kwargs)
        scene.model.opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
        return scene

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner, "build_scene", newton_scene)
        newton = simulate(scn, controller=PressStandin(robot, force=6.0, feedback=0.3))
    assert cg.contact_force.max() > 5.0
    np.testing.assert_allclose(cg.contact_force, newton.contact_force, atol=1e-3)
    np.testing.assert_allclose(cg.q, newton.q, atol=1e-6)
