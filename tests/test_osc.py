"""Properties of the operational-space laws (synthetic matrices and the MuJoCo closed loop)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.control.kernels import HAVE_NUMBA
from js10_env.control.osc import (
    ForceTarget,
    MotionTarget,
    OperationalSpaceController,
    OSCConfig,
    SphereObstacle,
    approach_damping_gain,
    dynamically_consistent_inverse,
    euler_rate_matrix,
    euler_zxz,
    joint_limit_torque,
    null_space_projector,
    obstacle_potential_force,
    operational_space_terms,
    selection_matrices,
    singularity_escape_torque,
    task_inertia,
)
from js10_env.errors import ConfigError, InputError
from js10_env.kinematics import solve_ik
from js10_env.model import AnalyticModel
from js10_env.plant import Plant
from js10_env.tasks import R_TOOL_DOWN, PolishingTask
from tests.conftest import random_states

Q_REGULAR = np.radians([0.0, -60.0, 130.0, 0.0, -45.0, 0.0])
BACKENDS = ["numpy", "numba"] if HAVE_NUMBA else ["numpy"]


def _synthetic(seed: int, rows: int = 6) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    jac = np.eye(rows, 6) + 0.3 * rng.normal(size=(rows, 6))  # well conditioned
    root = rng.normal(size=(6, 6))
    mass = root @ root.T + 6 * np.eye(6)
    return jac, np.linalg.inv(mass)


@pytest.mark.parametrize("rows", [3, 6])
def test_lambda_is_symmetric_positive_definite(rows: int) -> None:
    for seed in range(10):
        jac, ainv = _synthetic(seed, rows)
        for method in ("plain", "robust"):
            lam, lam_inv = task_inertia(jac, ainv, method)
            assert np.allclose(lam, lam.T, atol=1e-9)
            assert np.all(np.linalg.eigvalsh(lam) > 0)
            assert np.allclose(lam @ lam_inv, np.eye(rows), atol=1e-8)


def test_null_space_projector_is_idempotent_and_dynamically_consistent() -> None:
    for seed in range(10):
        jac, ainv = _synthetic(seed, 3)
        lam, _ = task_inertia(jac, ainv, "plain")
        jbar = dynamically_consistent_inverse(jac, ainv, lam)
        n_t = null_space_projector(jac, jbar)
        assert np.allclose(n_t @ n_t, n_t, atol=1e-10)
        assert np.allclose(jac @ ainv @ n_t, 0.0, atol=1e-10)  # eq. 3.43: J A^-1 N^T = 0
        assert np.allclose(jac @ jbar, np.eye(3), atol=1e-10)


def test_operational_space_terms_on_the_arm(model: AnalyticModel) -> None:
    for q, qd in random_states(10, seed=4):
        st = model.update(q, qd)
        lam, mu, p, jbar = operational_space_terms(st.jacobian[:3], st.jdot_qdot[:3], st.mass_matrix_inv, st.coriolis, st.gravity)
        assert np.allclose(p, jbar.T @ st.gravity)
        assert np.allclose(mu, jbar.T @ st.coriolis - lam @ st.jdot_qdot[:3])


def _closed_loop_acceleration(spec: ArmSpec, model: AnalyticModel, axes: tuple[int, ...], q: np.ndarray, qd: np.ndarray) -> float:
    plant = Plant(spec, PlantEffects.exact())
    plant.reset(q, qd)
    st = model.update(q, qd)
    ctrl = OperationalSpaceController(OSCConfig(task_axes=axes))
    target = MotionTarget(st.position + [0.03, -0.02, 0.01], st.rotation @ np.array([[1, 0, 0], [0, 0.995, -0.0998], [0, 0.0998, 0.995]]))
    out = ctrl.compute(st, target)
    d = plant.data
    d.qfrc_applied[:] = out.torque  # unclipped: the check is of the law, not of the motors
    mujoco.mj_forward(plant.model, d)
    acc = st.jacobian @ d.qacc + st.jdot_qdot
    return float(np.max(np.abs(acc[list(axes)] - out.f_star)))


@pytest.mark.parametrize("axes", [(0, 1, 2), (0, 1, 2, 3, 4, 5)])
def test_decoupled_closed_loop_gives_commanded_task_acceleration(spec: ArmSpec, model: AnalyticModel, axes: tuple[int, ...]) -> None:
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = Q_REGULAR + rng.uniform(-0.3, 0.3, 6)
        qd = rng.uniform(-1, 1, 6)
        assert _closed_loop_acceleration(spec, model, axes, q, qd) < 1e-6


@pytest.mark.filterwarnings("ignore:invalid value encountered in inv")  # the exactly singular case
def test_plain_inverse_blows_up_and_robust_stays_bounded_at_singularities(model: AnalyticModel) -> None:
    target_offset = np.array([0.05, 0.0, 0.05])
    results = {}
    for name, q5, q3 in (("elbow", 0.6, np.pi / 2), ("wrist", 0.0, 2.2)):
        for eps in (1e-2, 1e-4, 0.0):
            q = np.array([0.1, -1.2, q3 + (eps if name == "elbow" else 0.0), 0.2, q5 + (eps if name == "wrist" else 0.0), 0.1])
            st = model.update(q, np.zeros(6))
            target = MotionTarget(st.position + target_offset, st.rotation @ np.array([[1, 0, 0], [0, 0.98, -0.2], [0, 0.2, 0.98]]))
            robust = OperationalSpaceController(OSCConfig()).compute(st, target).torque
            assert np.all(np.isfinite(robust))
            assert np.max(np.abs(robust - st.gravity)) < 2000.0
            results[(name, eps)] = robust
            if eps > 0:
                plain = OperationalSpaceController(OSCConfig(inertia_inverse="plain")).compute(st, target).torque
                results[(name, eps, "plain")] = plain
    # The plain law grows without bound as the singularity nears; the robust one does not.
    for name in ("elbow", "wrist"):
        assert np.max(np.abs(results[(name, 1e-4, "plain")])) > 10 * np.max(np.abs(results[(name, 1e-4)]))


def test_singularity_escape_pushes_away_from_the_lock() -> None:
    mass = np.eye(6)
    q = np.radians([0, -60, 85, 0, 5, 0])
    tau = singularity_escape_torque(q, np.zeros(6), mass, gain=10.0, threshold=0.2, dissipation=0.0)
    # -grad V_0 increases |cos q3| (moves q3 below 85 deg) and |sin q5| (q5 up from 5 deg).
    assert tau[2] < 0 and tau[4] > 0 and np.allclose(tau[[0, 1, 3, 5]], 0)
    far = singularity_escape_torque(np.radians([0, -60, 30, 0, 60, 0]), np.zeros(6), mass, 10.0, 0.2, 0.0)
    assert np.allclose(far, 0)
    damped = singularity_escape_torque(q, np.ones(6), mass, 0.0, 0.2, 5.0)
    assert np.allclose(damped, -5.0)


def test_obstacle_potential_gradient_matches_finite_differences() -> None:
    obstacle = SphereObstacle((0.0, 0.0, 0.0), 0.1)
    gain, influence, radius = 1e-3, 0.1, 0.02

    def potential(p: np.ndarray) -> float:
        f = np.linalg.norm(p) - 0.1 - radius
        return 0.5 * gain * (1 / f - 1 / influence) ** 2 if f <= influence else 0.0

    p = np.array([0.12, 0.05, 0.03])
    force, clearance = obstacle_potential_force(p, radius, obstacle, gain, influence)
    h = 1e-7
    grad = np.array([(potential(p + h * e) - potential(p - h * e)) / (2 * h) for e in np.eye(3)])
    assert np.allclose(force, -grad, rtol=1e-5)
    assert clearance == pytest.approx(np.linalg.norm(p) - 0.12)
    assert not obstacle_potential_force(np.array([0.5, 0, 0]), radius, obstacle, gain, influence)[0].any()


def test_selection_matrices_are_complementary_projectors() -> None:
    rot = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, 0.8, -0.6], [0, 0.6, 0.8]])
    omega, omega_bar = selection_matrices(rot, (False, False, True))
    assert np.allclose(omega @ omega, omega) and np.allclose(omega_bar @ omega_bar, omega_bar)
    assert np.allclose(omega + omega_bar, np.eye(6)) and np.allclose(omega @ omega_bar, 0)
    assert np.allclose(omega_bar[:3, :3] @ rot[:, 2], rot[:, 2])  # the task z axis is force-controlled


def test_approach_damping_grows_as_the_tool_nears_the_workpiece() -> None:
    gains = [approach_damping_gain(d, 80.0, 0.1) for d in (0.2, 0.1, 0.075, 0.05, 0.0, -0.01)]
    assert gains == [0.0, 0.0, pytest.approx(20.0), pytest.approx(40.0), 80.0, 80.0]
    assert approach_damping_gain(0.05, 80.0, 0.1, "quadratic") == pytest.approx(20.0)


def test_euler_rate_matrix_maps_angular_velocity_to_euler_rates() -> None:
    import pinocchio as pin

    rot = pin.exp3(np.array([0.3, -0.5, 0.7]))
    omega = np.array([0.2, -0.1, 0.4])
    h = 1e-7
    rates = (euler_zxz(pin.exp3(omega * h) @ rot) - euler_zxz(pin.exp3(-omega * h) @ rot)) / (2 * h)
    assert np.allclose(euler_rate_matrix(euler_zxz(rot)) @ omega, rates, atol=1e-6)
    with pytest.raises(InputError, match="singular"):
        euler_rate_matrix(np.array([0.0, 0.0, 0.0]))


def test_force_control_holds_the_commanded_normal_force_at_a_rigid_contact(spec: ArmSpec, model: AnalyticModel) -> None:
    task = PolishingTask(thesis_setting=True)
    plant = Plant(spec, PlantEffects.exact(), scene=task.scene_xml())
    m, d = plant.model, plant.data
    d.mocap_pos[m.body("workpiece").mocapid[0]] = [0.85, 0.0, 0.45]
    start = np.array([0.85, 0.0, 0.502])
    plant.reset(solve_ik(model, start, R_TOOL_DOWN, task.q_seed))
    d.qacc[:] = 0.0
    mujoco.mj_inverse(m, d)
    mujoco.mj_rnePostConstraint(m, d)
    tare = plant.ft_wrench_world()
    mujoco.mj_forward(m, d)
    ctrl = OperationalSpaceController(OSCConfig())
    force = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0]))
    pad, work = m.geom("tool_pad").id, m.geom("workpiece").id
    normal, buf = [], np.zeros(6)
    leak = 0.0
    for _ in range(1500):
        st = model.update(d.qpos, d.qvel, check=False)
        out = ctrl.compute(st, MotionTarget(start + [0.0, 0.0, 0.3], R_TOOL_DOWN), force, plant.ft_wrench_world() - tare)
        # A motion command far above the surface must not enter the force axis (Omega F*).
        leak = max(leak, abs(out.f_star[2]))
        plant.step(out.torque)
        total = 0.0
        for i in range(d.ncon):
            if {int(d.contact[i].geom1), int(d.contact[i].geom2)} == {pad, work}:
                mujoco.mj_contactForce(m, d, i, buf)
                total += buf[0]
        normal.append(total)
    steady = float(np.mean(normal[-500:]))
    assert steady == pytest.approx(5.0, rel=0.02)
    assert leak < 1e-12


def test_bad_config_and_inputs_raise_naming_the_argument(model: AnalyticModel) -> None:
    with pytest.raises(ConfigError, match="kp"):
        OSCConfig(kp=-1.0)
    with pytest.raises(ConfigError, match="damping_ratio"):
        OSCConfig(damping_ratio=float("nan"))
    with pytest.raises(ConfigError, match="task_axes"):
        OSCConfig(task_axes=(0, 0, 7))
    with pytest.raises(ConfigError, match="inertia_inverse"):
        OSCConfig(inertia_inverse="pseudo")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="singularity_threshold"):
        OSCConfig(singularity_threshold=2.0)
    st = model.update(Q_REGULAR, np.zeros(6))
    with pytest.raises(InputError, match="measured_wrench"):
        OperationalSpaceController().compute(st, MotionTarget(st.position), ForceTarget(np.eye(3), (False, False, True), np.zeros(6)))
    with pytest.raises(ConfigError, match="threshold"):
        approach_damping_gain(0.1, 1.0, 0.0)


@pytest.mark.parametrize(
    "config",
    [
        {"task_axes": (0, 1, 2)},
        {"task_axes": (0, 1, 2), "singularity_gain": 50.0, "singularity_threshold": 0.9, "compensate_null_space_bias": False},
        {"task_axes": (0, 1, 2), "compensate_coriolis": False, "inertia_inverse": "plain"},
        {"task_axes": (0, 1, 2, 3, 4, 5)},
        {"task_axes": (0, 1, 2, 3, 4, 5), "force_kv": 3.0, "inertia_inverse": "plain"},
    ],
)
@pytest.mark.parametrize("backend", BACKENDS)
def test_lean_controller_equals_the_equation_by_equation_reference(model: AnalyticModel, config: dict, backend: str) -> None:
    """compute (lean production path: numba kernel or numpy calls) and compute_reference
    (eq. by eq.) give the same law, force integrator included."""
    rng = np.random.default_rng(11)
    lean = OperationalSpaceController(OSCConfig(**config), backend=backend)
    ref = OperationalSpaceController(OSCConfig(**config), backend="numpy")
    force = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0]))
    for q, qd in random_states(6, seed=12):
        st = model.update(q, qd)
        rot = st.rotation @ pin.exp3(np.array([0.1, 0.0, 0.0]))  # a proper rotation (R R^T = I)
        target = MotionTarget(st.position + rng.uniform(-0.05, 0.05, 3), rot, rng.uniform(-0.2, 0.2, 6), rng.uniform(-1, 1, 6))
        extra, null = rng.uniform(-1, 1, 6), rng.uniform(-5, 5, 6)
        wrench = np.array([0.3, -0.2, -4.0, 0.01, 0.02, 0.0])
        cases = [(None, None, None, None), (None, None, extra, null)]
        if len(config["task_axes"]) == 6:
            cases.append((force, wrench, extra, None))
        for f, w, e, n in cases:
            a = lean.compute(st, target, f, w, e, n)
            b = ref.compute_reference(st, target, f, w, e, n)
            scale = 1.0 + float(np.abs(b.torque).max())
            assert np.allclose(a.torque, b.torque, rtol=0, atol=1e-9 * scale)
            for name in ("f_star", "null_torque", "lam", "error"):
                assert np.allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-9), name
            assert np.allclose(lean.force_integral, ref.force_integral, rtol=0, atol=1e-12)


def test_joint_limit_potential_is_minus_a_times_its_gradient_and_pushes_off_the_limits() -> None:
    rng = np.random.default_rng(21)
    lower, upper = np.full(6, -2.0), np.full(6, 2.0)
    gain, margin = 50.0, 0.4
    mass = np.diag(rng.uniform(0.5, 2.0, 6))

    def potential(q: np.ndarray) -> float:
        d = np.minimum(q - lower, upper - q)
        return float(0.5 * gain * np.sum(np.maximum(margin - d, 0.0) ** 2))

    assert np.all(joint_limit_torque(np.zeros(6), mass, lower, upper, gain, margin) == 0.0)
    q = np.array([1.8, -1.9, 0.0, 1.65, -1.7, 0.3])
    torque = joint_limit_torque(q, mass, lower, upper, gain, margin)
    grad = np.array([(potential(q + h) - potential(q - h)) / 2e-6 for h in np.eye(6) * 1e-6])
    assert np.allclose(torque, -mass @ grad, rtol=1e-6, atol=1e-6)
    assert torque[0] < 0 < torque[1] and torque[2] == 0.0 and torque[3] < 0 < torque[4]
    with pytest.raises(ConfigError, match="margin"):
        joint_limit_torque(q, mass, lower, upper, gain, 0.0)


@pytest.mark.skipif(not HAVE_NUMBA, reason="kernel_inputs needs the compiled law")
def test_unchecked_force_targets_and_the_reused_selection_match_fresh_ones() -> None:
    """The env's per-step target (``ForceTarget.unchecked``) has the checked target's fields, and
    the controller's reuse of Omega, Omega-bar for a new target on the same ``task_rotation``
    array gives what a fresh controller builds; other axes on that array are not served the old
    selection. Omega-bar also projects onto the force axes (R diag(s) R^T's properties)."""
    rotation = pin.exp3(np.array([0.1, -0.2, 0.3]))
    wrench = np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0])
    checked, unchecked = ForceTarget(rotation, (False, False, True), wrench), ForceTarget.unchecked(rotation, (False, False, True), wrench)
    assert [getattr(unchecked, f) for f in ("task_rotation", "force_axes", "wrench", "moment_axes")] == [
        getattr(checked, f) for f in ("task_rotation", "force_axes", "wrench", "moment_axes")
    ]
    controller = OperationalSpaceController(OSCConfig())
    z, xz = (False, False, True), (True, False, True)
    for fz, axes in [(-5.0, z), (-3.0, z), (-3.0, xz), (-1.0, z), (-2.0, z)]:
        target = ForceTarget.unchecked(rotation, axes, np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]))
        omega, omega_bar, wrench_d = controller.kernel_inputs(target, 0.001)[2:5]
        fresh = OperationalSpaceController(OSCConfig()).kernel_inputs(ForceTarget(rotation.copy(), axes, target.wrench.copy()), 0.001)
        assert np.array_equal(omega, fresh[2]) and np.array_equal(omega_bar, fresh[3])
        assert np.array_equal(wrench_d, target.wrench)
        np.testing.assert_allclose(omega[:3, :3] + omega_bar[:3, :3], np.eye(3), atol=1e-15)
        for axis, forced in enumerate(axes):  # Omega-bar keeps a force axis of the task frame, removes a motion axis
            np.testing.assert_allclose(omega_bar[:3, :3] @ rotation[:, axis], rotation[:, axis] if forced else np.zeros(3), atol=1e-14)
