"""The Drake engine: the nominal stroke passes the MuJoCo thresholds, the mat sums the contact
patch, unsupported scenario fields raise, and both engines meet the SimEngine interface."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import ParameterError, UnsupportedScenarioError
from kdtransfer.sim import MatSpec, Scenario, SimEngine, simulate
from kdtransfer.sim.drake import DrakeContact, DrakeEngine

EXACT = MatSpec(noise_rel=0.0, resolution=0.0, threshold=0.0)
# a 4 cm line in 1 s, from 4 mm above the surface, stopping 0.2 s after the reference
SHORT = {"length": 0.04, "duration": 1.0, "start_height": 0.004, "settle_time": 0.2}


def _pressing(scn: Scenario, contact: DrakeContact, robot, depth: float = 8e-4) -> DrakeEngine:
    eng = DrakeEngine(scn, contact)
    eng.reset(start_posture(robot, xy=(0.01, 0.0), height=-depth))
    return eng


def test_both_engines_implement_the_interface(robot):
    scn = Scenario.line_drawing()
    for eng in (kd.sim.make_engine(scn), kd.sim.make_engine(scn, "drake")):
        assert isinstance(eng, SimEngine)
        q0 = start_posture(robot, xy=(0.0, 0.0), height=0.01)
        eng.reset(q0)
        np.testing.assert_array_equal(eng.qpos, q0)
        pose = robot.tip_pose(q0)
        np.testing.assert_allclose(eng.tip_pos, pose.translation, atol=1e-12)
        np.testing.assert_allclose(eng.tip_rot.reshape(3, 3), pose.rotation, atol=1e-12)
        jac = np.zeros((3, eng.nv))
        eng.tip_jacobian(jac)
        np.testing.assert_allclose(jac, robot.tip_jacobian(q0)[:3], atol=1e-12)
        assert eng.time == 0.0 and eng.dt == 1e-3
        eng.step()
        assert eng.time == pytest.approx(1e-3) and eng.qvel.any()  # it falls under gravity


def test_drake_nominal_8n_stroke_meets_the_thresholds():
    res = simulate(Scenario.line_drawing(force=8.0, **SHORT), seed=0, engine="drake")
    m = res.metrics
    assert m["force_rel_rmse"] <= 0.05
    assert m["path_rmse"] <= 1e-3
    assert m["contact_losses"] == 0
    assert m["contact_chatter"] == 0
    assert m["torque_violations"] == 0
    # point contact at the default 6e3 N/m: the tip sinks F/k under the wrist's 8 N
    assert m["max_depth"] == pytest.approx(8.0 / DrakeContact().stiffness, rel=0.1)
    assert np.isfinite(res.mat_sum).all() and res.mat_sum.max() > 7.0


@pytest.mark.parametrize("model", ["point", "hydroelastic"])
def test_drake_mat_reads_the_contact_force_and_sums_the_patch(robot, model):
    """F_r equals the solver's normal force; the hydroelastic patch is dozens of faces inside one
    or two cells, so a mat that overwrote instead of summing would read a fraction of it."""
    contact = DrakeContact(model=model, resolution_hint=0.001)
    eng = _pressing(Scenario.line_drawing(), contact, robot)
    eng.step()  # outputs of the step from the pressing state
    mat = eng.make_mat(EXACT, 10, np.random.default_rng(0))
    fn = float(eng.pen_force @ eng.surface.normal)
    assert fn > 1.0
    contacts = eng.surface_contacts()
    if model == "point":
        assert len(contacts) == 1
    else:
        assert len(contacts) > 10  # the patch's faces
    total = eng.capture_mat(mat, 0.0)
    assert total == pytest.approx(fn, rel=1e-9)
    assert mat.frames[0].sum() == pytest.approx(fn, rel=1e-9)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("surface_stiffness", (0.005, 1.0)),
        ("surface_solimp", (0.9, 0.95, 0.001)),
        ("surface_step", (0.5, 0.002)),
    ],
)
def test_fields_drake_cannot_honour_raise(field, value):
    scn = Scenario.line_drawing(**{field: value})
    with pytest.raises(UnsupportedScenarioError, match=rf"Scenario\.{field}"):
        simulate(scn, engine="drake")


def test_engine_and_contact_arguments_are_checked():
    scn = Scenario.line_drawing()
    with pytest.raises(ParameterError, match="engine must be one of"):
        simulate(scn, engine="bullet")
    with pytest.raises(ParameterError, match="DrakeContact is for engine='drake'"):
        simulate(scn, contact=DrakeContact())
    with pytest.raises(ParameterError, match=r"DrakeContact\.stiffness"):
        DrakeContact(stiffness=-1.0)
    with pytest.raises(ParameterError, match=r"DrakeContact\.model"):
        DrakeContact(model="soft")


def test_drake_honours_friction_pen_mass_and_surface_pose(robot):
    """The scenario's world reaches the plant: the pen's mass, the surface's height, μ."""
    base = _pressing(Scenario.line_drawing(), DrakeContact(), robot)
    heavy = DrakeEngine(Scenario.line_drawing(tool_mass=0.2, arm_mass_scale=1.2), DrakeContact())
    assert heavy.pen_mass == pytest.approx(0.2)
    assert heavy.plant.CalcTotalMass(heavy.pc) == pytest.approx(
        base.plant.CalcTotalMass(base.pc)
        + 0.15
        + 0.2
        * sum(base.plant.GetBodyByName(f"j2s6s200_link_{i}").default_mass() for i in range(1, 7))
    )
    high = DrakeEngine(Scenario.line_drawing(surface_offset=0.005), DrakeContact())
    np.testing.assert_allclose(high.surface.origin - base.surface.origin, [0, 0, 0.005])
    high.reset(start_posture(robot, xy=(0.01, 0.0), height=0.003))  # 2 mm into the raised one
    high.step()
    assert float(high.pen_force @ high.surface.normal) > 5.0
    slip = {}
    for mu in (0.2, 0.6):
        eng = _pressing(Scenario.line_drawing(friction=mu), DrakeContact(), robot)
        eng.qvel[:] = 0.0
        v = np.zeros(eng.nv)
        v[0] = 0.05  # the base joint sweeps the tip sideways: sliding friction ≈ μ f_n
        eng.plant.SetVelocities(eng.pc, v)
        eng.step()
        f = eng.pen_force
        n = eng.surface.normal
        slip[mu] = float(np.linalg.norm(f - (f @ n) * n) / (f @ n))
    assert slip[0.2] == pytest.approx(0.2, rel=0.05)
    assert slip[0.6] == pytest.approx(0.6, rel=0.05)


def test_drake_surface_removal_stops_every_contact(robot):
    eng = _pressing(Scenario.line_drawing(), DrakeContact(), robot)
    eng.step()
    assert float(eng.pen_force @ eng.surface.normal) > 1.0
    eng.remove_surface()
    eng.step()
    assert not eng.pen_force.any() and not eng.surface_contacts()
    assert not eng.constraint_torque.any()


def test_drake_plant_dynamics_agree_with_the_controllers_model(robot):
    """The parsed MJCF in Drake has Pinocchio's M(q) (armature as reflected rotor inertia),
    gravity torques and Coriolis terms, at random configurations."""
    eng = DrakeEngine(Scenario.line_drawing(), DrakeContact())
    plant, pc = eng.plant, eng.pc
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = robot.random_configuration(rng)
        v = rng.uniform(-1.0, 1.0, eng.nv)
        plant.SetPositions(pc, q)
        plant.SetVelocities(pc, v)
        m = robot.mass_matrix(q)
        np.testing.assert_allclose(plant.CalcMassMatrix(pc), m, rtol=0, atol=1e-12 * abs(m).max())
        g = robot.gravity(q)
        np.testing.assert_allclose(-plant.CalcGravityGeneralizedForces(pc), g, atol=1e-10)
        coriolis = robot.bias(q, v) - g
        np.testing.assert_allclose(plant.CalcBiasTerm(pc), coriolis, atol=1e-10)
