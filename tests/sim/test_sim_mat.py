"""The simulated MS9717 mat: cell geometry, load sharing, F_r = Σ cells, frame rate, latency."""

from __future__ import annotations

import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.sim import MatSpec, Scenario, SensorSpec, cell_forces, simulate
from kdtransfer.sim.mat import cell_weights

EXACT = MatSpec(noise_rel=0.0, resolution=0.0, threshold=0.0)


def test_default_geometry_is_16_by_10_cells_centred_on_the_surface_origin():
    spec = MatSpec()
    assert spec.shape == (16, 10)
    assert spec.size == pytest.approx((0.16, 0.10))
    x, y = spec.cell_centres()
    assert x[0] == pytest.approx(-0.075) and x[-1] == pytest.approx(0.075)
    assert y[0] == pytest.approx(-0.045) and y[-1] == pytest.approx(0.045)


def test_load_at_a_cell_centre_lands_on_that_cell_only():
    spec = MatSpec()
    x, y = spec.cell_centres()
    grid = cell_forces(spec, [(x[3], y[7])], [5.0])
    assert grid[3, 7] == pytest.approx(5.0)
    assert grid.sum() == pytest.approx(5.0)
    assert np.count_nonzero(grid > 1e-12) == 1


def test_load_between_four_centres_is_shared_equally():
    spec = MatSpec()
    x, y = spec.cell_centres()
    grid = cell_forces(spec, [((x[5] + x[6]) / 2, (y[2] + y[3]) / 2)], [4.0])
    np.testing.assert_allclose(grid[5:7, 2:4], np.full((2, 2), 1.0), atol=1e-12)
    assert grid.sum() == pytest.approx(4.0)


def test_point_mode_puts_the_load_on_the_containing_cell():
    spec = MatSpec(spread="point")
    grid = cell_forces(spec, [(-0.0749, 0.0001), (0.079, -0.049)], [1.0, 2.0])
    assert grid[0, 5] == 1.0 and grid[15, 0] == 2.0 and grid.sum() == 3.0


@pytest.mark.parametrize("spread", ["bilinear", "point"])
def test_sum_of_cells_equals_the_load_inside_the_area_and_zero_outside(spread):
    spec = MatSpec(spread=spread, pitch=(0.008, 0.012))
    rng = np.random.default_rng(0)
    hx, hy = spec.size[0] / 2, spec.size[1] / 2
    pts = rng.uniform([-hx, -hy], [hx, hy], size=(200, 2))
    f = rng.uniform(0.1, 10.0, size=200)
    assert cell_forces(spec, pts, f).sum() == pytest.approx(f.sum(), rel=1e-12)
    outside = [(hx + 1e-4, 0.0), (0.0, -hy - 1e-4), (-0.2, 0.2)]
    assert cell_forces(spec, outside, [1.0, 1.0, 1.0]).sum() == 0.0
    assert cell_weights(spec, hx + 1e-4, 0.0) == []


def test_positive_x_maps_to_higher_rows_and_positive_y_to_higher_columns():
    spec = MatSpec()
    g = cell_forces(spec, [(0.05, -0.03)], [1.0])
    i, j = np.unravel_index(g.argmax(), g.shape)
    assert i > spec.rows / 2 and j < spec.cols / 2


def test_bad_mat_parameters_and_shapes_are_rejected():
    with pytest.raises(ParameterError, match="pitch"):
        MatSpec(pitch=(0.0, 0.01))
    with pytest.raises(ParameterError, match="spread"):
        MatSpec(spread="gauss")
    with pytest.raises(ParameterError, match="noise_rel"):
        MatSpec(noise_rel=float("nan"))
    with pytest.raises(ShapeError):
        cell_forces(MatSpec(), [(0.0, 0.0)], [1.0, 2.0])
    with pytest.raises(ParameterError, match="whole number"):
        simulate(Scenario.line_drawing(duration=0.1, mat=MatSpec(rate=300.0)))


@pytest.fixture(scope="module")
def pressing(robot):
    """0.4 s pressing ~6 N at the stroke start with an exact (noise-free) mat."""
    scn = Scenario.line_drawing(
        duration=0.4,
        start_height=0.002,
        settle_time=0.0,
        mat=EXACT,
        force_source="mat",
        sensor=SensorSpec(delay=0.0),
    )
    return simulate(scn, controller=PressStandin(robot, force=6.0))


def test_mat_frames_sum_to_the_mujoco_contact_force_at_their_ticks(pressing):
    res = pressing
    k = np.round(res.mat_t / res.dt).astype(int)
    f_true = res.contact_force[k]
    assert f_true[25:].min() > 5.0  # pressing after the touch-down transient
    np.testing.assert_allclose(res.mat_sum, f_true, atol=1e-9)
    np.testing.assert_allclose(res.mat_frames.sum(axis=(1, 2)), res.mat_sum, atol=1e-12)


def test_mat_cells_are_loaded_where_the_pen_is(pressing):
    res = pressing
    k = round(res.mat_t[-1] / res.dt)
    x, y, _ = res.tip_surface[k]
    expected = cell_forces(MatSpec(), [(x, y)], [res.mat_sum[-1]])
    # the contact point is within ~0.1 mm of the tip site (pen tilt × 2 mm tip radius)
    np.testing.assert_allclose(res.mat_frames[-1], expected, atol=0.02)
    rows = np.flatnonzero(res.mat_frames[-1].sum(axis=1))
    assert set(rows) <= {1, 2}  # x = −0.06 m lies between row centres −0.065 and −0.055


def test_frames_come_at_the_mat_rate_and_reach_the_reader_after_its_latency(pressing):
    res = pressing
    np.testing.assert_allclose(np.diff(res.mat_t), 0.01, atol=1e-12)
    period, latency = 10, 10  # ticks: 100 Hz frames, 10 ms latency
    ticks = np.flatnonzero(res.ctrl_tick)
    ticks = ticks[ticks >= latency]
    frame = (ticks - latency) // period
    np.testing.assert_array_equal(res.measured_force[ticks], res.mat_sum[frame])
    # mat_force log = F_r of the latest captured frame, held
    np.testing.assert_array_equal(
        res.mat_force[::period], res.mat_sum[: len(res.mat_force[::period])]
    )


def test_mat_noise_is_seeded_and_of_the_configured_size(robot):
    scn = Scenario.line_drawing(
        duration=0.6,
        start_height=0.002,
        settle_time=0.0,
        mat=MatSpec(noise_rel=0.05, resolution=0.0, threshold=0.0),
    )
    a = simulate(scn, controller=PressStandin(robot, force=6.0), seed=3)
    b = simulate(scn, controller=PressStandin(robot, force=6.0), seed=3)
    c = simulate(scn, controller=PressStandin(robot, force=6.0), seed=4)
    np.testing.assert_array_equal(a.mat_sum, b.mat_sum)
    assert not np.array_equal(a.mat_sum, c.mat_sum)
    k = np.round(a.mat_t / a.dt).astype(int)
    sel = slice(20, None)
    rel = a.mat_sum[sel] / a.contact_force[k][sel] - 1.0
    # four cells with gain noise 5 % each: the sum's relative std is 5 % · √Σw² ∈ [2.5 %, 5 %]
    assert 0.015 < rel.std() < 0.06
    assert abs(rel.mean()) < 0.02


def test_contact_sensor_and_contact_list_give_the_same_frames(robot, monkeypatch):
    """The mat reads MuJoCo's surface contact sensor; without it (or with more contacts than
    its slots) it reads MjData.contact one by one: the same frames, bit for bit."""
    from kdtransfer.sim import mat as mat_module

    scn = Scenario.line_drawing(
        duration=0.3, start_height=0.002, settle_time=0.0, mat=MatSpec(noise_rel=0.05)
    )
    fast = simulate(scn, controller=PressStandin(robot, force=6.0), seed=3)
    monkeypatch.setattr(mat_module, "surface_contact_sensor", lambda model, geom: (-1, 0))
    slow = simulate(scn, controller=PressStandin(robot, force=6.0), seed=3)
    assert fast.mat_sum.max() > 5.0
    np.testing.assert_array_equal(fast.mat_frames, slow.mat_frames)
    np.testing.assert_array_equal(fast.mat_sum, slow.mat_sum)


def _pen_and_ball_on_the_mat(robot):
    """The drawing scene with a 10 g ball resting on the mat beside the pressing pen tip."""
    import mujoco

    from kdtransfer.control.shared.start_posture import start_posture
    from kdtransfer.robot import mjcf
    from kdtransfer.sim.scene import PEN_BODY

    spec = mujoco.MjSpec.from_string(
        mjcf.scene_xml(), include={mjcf.ROBOT_FILE: mjcf.robot_xml().encode()}
    )
    spec.add_exclude(bodyname1=PEN_BODY, bodyname2="world")
    ball = spec.worldbody.add_body(pos=[0.48, 0.025, 0.0099])
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.01)
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[:6] = start_posture(robot, xy=(-0.06, 0.0), height=-0.001)
    d.qpos[6:9] = [0.48, 0.025, 0.0099]
    d.qpos[9] = 1.0
    mujoco.mj_forward(m, d)
    return m, d, m.geom("surface").id, m.body("drawing_surface").id


def test_several_contacts_load_the_cells_of_each(robot):
    import mujoco

    from kdtransfer.sim.mat import SimulatedMat

    m, d, surface, body = _pen_and_ball_on_the_mat(robot)
    f6, xy, fn = np.zeros(6), [], []
    for k in range(d.ncon):
        if surface in d.contact.geom[k]:
            mujoco.mj_contactForce(m, d, k, f6)
            xy.append(d.contact.pos[k][:2] - [0.45, 0.0])  # the untilted surface frame
            fn.append(f6[0])
    assert len(fn) == 2 and min(fn) > 0.0
    want = cell_forces(EXACT, xy, fn)
    for adr_slots in (None, (-1, 0)):  # the sensor, then the contact list
        mat = SimulatedMat(EXACT, m, surface, body, 1e-3, 10, np.random.default_rng(0))
        if adr_slots is not None:
            mat.sensor_adr, mat.sensor_slots = adr_slots
        assert mat.capture(d, 0.0) == pytest.approx(sum(fn), rel=1e-12)
        np.testing.assert_allclose(mat.frames[0], want, atol=1e-12)
    # more contacts than the sensor's slots: read one by one, the same frame
    mat = SimulatedMat(EXACT, m, surface, body, 1e-3, 10, np.random.default_rng(0))
    assert mat.sensor_adr >= 0 and mat.sensor_slots >= 2
    mat.sensor_slots = 1
    mat.capture(d, 0.0)
    np.testing.assert_allclose(mat.frames[0], want, atol=1e-12)


def test_the_sensor_has_a_slot_for_every_contact_the_surface_can_have():
    import mujoco

    from kdtransfer.sim import build_scene
    from kdtransfer.sim.mat import surface_contact_sensor

    scene = build_scene()
    m, s = scene.model, scene.surface_geom
    adr, slots = surface_contact_sensor(m, s)
    assert adr >= 0
    # every geom that can collide with the surface, at MuJoCo's most contacts per pair
    most = 0
    for g in range(m.ngeom):
        if g != s and (
            m.geom_contype[g] & m.geom_conaffinity[s] or m.geom_contype[s] & m.geom_conaffinity[g]
        ):
            if m.geom_bodyid[g] != m.geom_bodyid[s] and m.body_weldid[m.geom_bodyid[g]] != 0:
                most += mujoco.mj_maxContact(m, g, s, 0)
    assert most == slots == 21
