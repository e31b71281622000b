"""The analytic model (Pinocchio) against MuJoCo on the same MJCF, and against finite differences."""

import mujoco
import numpy as np
import pytest

from js10_env.arm import ASSETS_DIR, ArmSpec, PlantEffects, build_mjcf
from js10_env.control import kernels
from js10_env.errors import ConfigError, InputError, ModelFileError
from js10_env.model import AnalyticModel
from js10_env.plant import Plant
from tests.conftest import random_states


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


DYNAMICS = ["compiled", "pinocchio"] if kernels.HAVE_NUMBA else ["pinocchio"]


@pytest.mark.parametrize("dynamics", DYNAMICS)
@pytest.mark.parametrize("frame", ["tool_tip", "flange"])
def test_pinocchio_matches_mujoco_on_random_states(spec: ArmSpec, frame: str, dynamics: str) -> None:
    am = AnalyticModel(spec, frame=frame, dynamics=dynamics)
    assert am.dynamics == dynamics
    plant = Plant(spec, PlantEffects.exact())
    m, d = plant.model, plant.data
    sid = m.site(frame).id
    mass = np.zeros((6, 6))
    jp, jr = np.zeros((3, 6)), np.zeros((3, 6))
    for q, qd in random_states(120):
        st = am.update(q, qd)
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, mass)
        mujoco.mj_jacSite(m, d, jp, jr, sid)
        assert _rel(st.position, d.site_xpos[sid]) < 1e-8
        assert _rel(st.rotation, d.site_xmat[sid].reshape(3, 3)) < 1e-8
        assert _rel(st.jacobian, np.vstack([jp, jr])) < 1e-8
        assert _rel(st.mass_matrix, mass) < 1e-8
        assert _rel(st.coriolis + st.gravity, d.qfrc_bias) < 1e-8
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        assert _rel(st.gravity, d.qfrc_bias) < 1e-8


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="the compiled dynamics need numba")
@pytest.mark.parametrize("frame", ["tool_tip", "flange", "link3"])
def test_compiled_chain_equals_pinocchio_compute_all_terms(spec: ArmSpec, frame: str) -> None:
    """js10_env.chain.chain_terms on Pinocchio's parameters gives Pinocchio's computeAllTerms
    outputs (pose, J, A, nle, g, Jdot qdot) at random states, also for a frame on an inner
    link (J's outer columns zero), and for a second link length d1."""
    for arm in (spec, ArmSpec.js10(d1=0.45)):
        fast, ref = AnalyticModel(arm, frame=frame, dynamics="compiled"), AnalyticModel(arm, frame=frame, dynamics="pinocchio")
        for q, qd in random_states(60, seed=7):
            got = [np.array(a) for a in fast.terms(q, qd)]
            want = [np.array(a) for a in ref.terms(q, qd)]
            want[2] = np.triu(want[2]) + np.triu(want[2], 1).T  # crba fills only the upper triangle
            for name, a, b in zip(("pose", "J", "A", "nle", "g", "Jdot qdot"), got, want, strict=True):
                assert _rel(a, b) < 1e-12, name
            if frame == "link3":
                assert np.all(got[1][:, 3:] == 0.0)
        st_fast, st_ref = fast.update(q, qd), ref.update(q, qd)
        assert _rel(st_fast.mass_matrix_inv, st_ref.mass_matrix_inv) < 1e-11


def test_dynamics_argument_is_checked(spec: ArmSpec) -> None:
    with pytest.raises(ConfigError, match="dynamics must be"):
        AnalyticModel(spec, dynamics="featherstone")
    with pytest.raises(ConfigError, match="dynamics='compiled' needs numba"):
        AnalyticModel(spec, backend="numpy", dynamics="compiled")
    assert AnalyticModel(spec, backend="numpy").dynamics == "pinocchio"  # auto falls back


def test_mass_matrix_inverse_and_symmetry(model: AnalyticModel) -> None:
    for q, qd in random_states(20, seed=1):
        st = model.update(q, qd)
        assert np.allclose(st.mass_matrix, st.mass_matrix.T, atol=0)
        assert np.allclose(st.mass_matrix @ st.mass_matrix_inv, np.eye(6), atol=1e-9)


def test_jacobian_and_jdot_qdot_against_finite_differences(model: AnalyticModel) -> None:
    h = 1e-6
    for q, qd in random_states(20, seed=2):
        st = model.update(q, qd)
        for i in range(6):
            dq = np.zeros(6)
            dq[i] = h
            p1, r1 = model.frame_pose(q + dq)
            p0, r0 = model.frame_pose(q - dq)
            assert np.allclose((p1 - p0) / (2 * h), st.jacobian[:3, i], atol=1e-6)
            omega_hat = (r1 - r0) / (2 * h) @ st.rotation.T
            assert np.allclose([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]], st.jacobian[3:, i], atol=1e-6)
        j_plus = model.update(q + h * qd, qd).jacobian
        j_minus = model.update(q - h * qd, qd).jacobian
        assert np.allclose((j_plus - j_minus) / (2 * h) @ qd, st.jdot_qdot, atol=1e-6)


def test_point_jacobian_against_finite_differences(model: AnalyticModel) -> None:
    q, qd = random_states(1, seed=3)[0]
    model.update(q, qd)
    offset = np.array([0.0, -0.3, 0.02])
    p, jac = model.point_jacobian(q, "link3", offset)
    h = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        model.update(q + dq, qd)
        p1, _ = model.point_jacobian(q + dq, "link3", offset)
        assert np.allclose((p1 - p) / h, jac[:, i], atol=1e-5)


def test_committed_asset_is_the_generator_output() -> None:
    assert (ASSETS_DIR / "js10.xml").read_text() == build_mjcf(ArmSpec.js10())


def test_joint_zero_and_reach_match_the_reference(model: AnalyticModel) -> None:
    flange, rot = model.frame_pose(np.radians([0, -90, 90, 0, 0, 0]), "flange")
    assert np.allclose(flange, [0.1, 0.0, 0.49 + 0.65 + 0.6 + 0.125], atol=1e-12)  # stretched arm
    assert np.allclose(rot, np.eye(3), atol=1e-12)
    upper, _ = model.frame_pose(np.zeros(6), "link3")
    assert np.allclose(upper, [0.75, 0.0, 0.49], atol=1e-12)  # upper arm along +x at q = 0


def test_bad_inputs_name_the_argument(model: AnalyticModel, spec: ArmSpec) -> None:
    with pytest.raises(InputError, match="q must be finite"):
        model.update(np.array([np.nan, 0, 0, 0, 0, 0]), np.zeros(6))
    with pytest.raises(InputError, match=r"qd must have shape \(6,\)"):
        model.update(np.zeros(6), np.zeros(5))
    with pytest.raises(InputError, match="frame 'nope'"):
        AnalyticModel(spec, frame="nope")
    with pytest.raises(ModelFileError, match="model_file"):
        AnalyticModel(spec, model_file="/does/not/exist.xml")
    with pytest.raises(ConfigError, match="d1"):
        ArmSpec.js10(d1=float("nan"))
    with pytest.raises(ConfigError, match="payload_error"):
        PlantEffects(payload_error=-1.0)


def test_plant_effects_are_unknown_to_the_model(spec: ArmSpec) -> None:
    realistic = Plant(spec, PlantEffects())
    exact = Plant(spec, PlantEffects.exact())
    assert realistic.model.body("payload_error").mass[0] == pytest.approx(0.15)
    assert np.all(realistic.model.dof_frictionloss > 0) and np.all(exact.model.dof_frictionloss == 0)
    assert np.all(realistic.model.dof_damping > 0) and np.all(exact.model.dof_damping == 0)
    # The analytic model is the nominal arm: its total mass lacks the payload error.
    am = AnalyticModel(spec)
    nominal = sum(am.model.inertias[i].mass for i in range(1, am.model.njoints))
    assert nominal == pytest.approx(sum(exact.model.body_mass[1:]), rel=1e-6)
