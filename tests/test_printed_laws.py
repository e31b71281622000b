"""The thesis's laws as printed (eq. 4.4, 4.5, 4.16, 4.18-4.19), each an option next to the default.

Every expectation is built independently of the code under test: closed forms, finite
differences, MuJoCo as the plant of a closed loop, Pinocchio's frames.
"""

import math
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from js10_env.arm import ArmSpec, PlantEffects
from js10_env.config import THESIS_LITERAL_ENV, THESIS_LITERAL_OSC, EnvConfig
from js10_env.control.kernels import HAVE_NUMBA, approach_damping, singularity_escape_gradient
from js10_env.control.osc import (
    ForceTarget,
    MotionTarget,
    OperationalSpaceController,
    OSCConfig,
    SphereObstacle,
    approach_damping_gain,
    singularity_escape_torque,
)
from js10_env.env import JS10Env
from js10_env.errors import ConfigError
from js10_env.model import AnalyticModel
from js10_env.obstacle import THESIS_PSP_FRAMES, ObstaclePotential, thesis_points
from js10_env.plant import Plant

Q_REGULAR = np.radians([0.0, -60.0, 130.0, 0.0, -45.0, 0.0])
BACKENDS = ["numpy", "numba"] if HAVE_NUMBA else ["numpy"]
FORCE = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0]))


# --------------------------------------------------------------------------- eq. 4.16


def _contact_closed_loop(spec: ArmSpec, model: AnalyticModel, config: OSCConfig, backend: str, reference: bool, seed: int) -> tuple:
    """One control step on the exact MuJoCo plant with a contact wrench F_c (the tool pushing on
    the world, so the world pushes -F_c on the tool) read exactly by the sensor: the task
    acceleration MuJoCo gives, and what it must be by hand."""
    rng = np.random.default_rng(seed)
    q, qd = Q_REGULAR + rng.uniform(-0.2, 0.2, 6), rng.uniform(-0.5, 0.5, 6)
    contact = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), -rng.uniform(3.0, 8.0), 0.0, 0.0, 0.0])
    plant = Plant(spec, PlantEffects.exact())
    plant.reset(q, qd)
    st = model.update(q, qd)
    ctrl = OperationalSpaceController(config, backend=backend)
    target = MotionTarget(st.position + rng.uniform(-0.02, 0.02, 3), st.rotation, np.r_[rng.uniform(-0.1, 0.1, 3), 0, 0, 0])
    law = ctrl.compute_reference if reference else ctrl.compute
    out = law(st, target, FORCE, contact)
    d = plant.data
    d.qfrc_applied[:] = out.torque - st.jacobian[:3].T @ contact[:3]  # the world's reaction on the tool
    mujoco.mj_forward(plant.model, d)
    acc = (st.jacobian @ d.qacc + st.jdot_qdot)[:3]
    # by hand: F*_motion (eq. 4.1) on x, y; the force servo on z (Omega-bar = diag(0, 0, 1))
    kp = float(config.kp)  # type: ignore[arg-type]
    kv = 2.0 * float(config.damping_ratio) * math.sqrt(kp)  # type: ignore[arg-type]
    f_motion = target.acceleration[:3] - kv * (st.twist[:3] - target.velocity[:3]) - kp * (st.position - target.position)
    f_err = FORCE.wrench[2] - contact[2]
    integral = ctrl.force_integral[2]
    full = np.zeros((plant.model.nv, plant.model.nv))
    mujoco.mj_fullM(plant.model, d, full)
    jac = st.jacobian[:3]
    lam = np.linalg.inv(jac @ np.linalg.inv(full) @ jac.T)
    expected = f_motion.copy()
    if config.force_law == "printed":  # closed loop eq. 4.18: Omega-bar vdot = Omega-bar F*_force
        expected[2] = config.force_kp * f_err + integral
    else:  # Lambda vdot = Omega-bar (F_d + k_pf e + I) - F_c on z, F_c uncompensated on x, y
        servo = np.array([0.0, 0.0, FORCE.wrench[2] + config.force_kp * f_err + integral])
        expected[2] = 0.0
        expected = expected + np.linalg.solve(lam, servo - contact[:3])
    return acc, expected


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("reference", [False, True])
@pytest.mark.parametrize("force_law", ["servo", "printed"])
def test_force_laws_give_their_closed_loops_on_the_mujoco_plant(spec: ArmSpec, model: AnalyticModel, backend: str, reference: bool, force_law: str) -> None:
    """Eq. 4.16 as printed (Lambda Omega-bar F*_force + F_sensor) decouples the force axis into
    vdot = F*_force = k_pf (F_d - F) + k_if int (eq. 4.18's second line); the default servo gives
    Lambda vdot = Omega-bar (F_d + k_pf e + I) - F_c. Both keep x, y at F*_motion only with the
    printed law (which feeds the sensed tangential wrench forward)."""
    config = OSCConfig(task_axes=(0, 1, 2), kp=900.0, force_law=force_law, force_kp=0.4, force_ki=20.0)  # type: ignore[arg-type]
    for seed in range(4):
        acc, expected = _contact_closed_loop(spec, model, config, backend, reference, seed)
        np.testing.assert_allclose(acc, expected, rtol=0, atol=1e-6)


def test_printed_force_law_paths_agree(model: AnalyticModel) -> None:
    """The compiled kernel, the numpy lean path and the equation-by-equation path agree on the
    printed force law to 1e-9 (integrator included, over several steps in contact)."""
    outs = []
    for backend, reference in [(b, False) for b in BACKENDS] + [("numpy", True)]:
        ctrl = OperationalSpaceController(OSCConfig(task_axes=(0, 1, 2), force_law="printed", force_kp=0.25, force_ki=30.0), backend=backend)
        rng = np.random.default_rng(2)
        torques = []
        for _ in range(4):
            st = model.update(Q_REGULAR + rng.uniform(-0.1, 0.1, 6), rng.uniform(-0.3, 0.3, 6))
            wrench = np.r_[rng.normal(0, 1, 2), -rng.uniform(4, 6), rng.normal(0, 0.1, 3)]
            law = ctrl.compute_reference if reference else ctrl.compute
            torques.append(law(st, MotionTarget(st.position + 0.01, st.rotation), FORCE, wrench).torque.copy())
        outs.append(np.array(torques))
    for other in outs[1:]:
        np.testing.assert_allclose(other, outs[0], rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- eq. 4.4


def _v0(q: np.ndarray, gain: float, s0: float, two_sided: bool) -> float:
    total = 0.0
    for s in (abs(math.cos(q[2])), abs(math.sin(q[4]))):
        if two_sided or s < s0:
            total += 0.5 * gain * (s - s0) ** 2
    return total


@pytest.mark.parametrize("two_sided", [False, True])
def test_eq_4_4_gradient_is_the_finite_difference_of_its_potential(two_sided: bool) -> None:
    """grad V_0 of eq. 4.4, one- or two-sided, against a central difference of V_0 = sum 1/2 k
    (|S| - S_0)^2 written out here, on poses on both sides of S_0; the two-sided form is
    non-zero where |S| > S_0 (the printed formula has no condition), the one-sided is zero."""
    rng = np.random.default_rng(11)
    gain, s0, h = 50.0, 0.3, 1e-6
    outside = 0
    for _ in range(40):
        q = rng.uniform(-2.5, 2.5, 6)
        grad = singularity_escape_gradient(q, gain, s0, two_sided)
        fd = np.zeros(6)
        for i in (2, 4):
            dq = np.zeros(6)
            dq[i] = h
            fd[i] = (_v0(q + dq, gain, s0, two_sided) - _v0(q - dq, gain, s0, two_sided)) / (2 * h)
        np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-7)
        mass = np.eye(6) * 2.0
        torque = singularity_escape_torque(q, np.zeros(6), mass, gain, s0, 0.0, two_sided)
        np.testing.assert_allclose(torque, -mass @ grad, rtol=0, atol=1e-12)
        if abs(math.cos(q[2])) > s0 and abs(math.sin(q[4])) > s0:
            outside += 1
            assert np.any(grad != 0.0) == two_sided
    assert outside >= 5


def test_two_sided_option_reaches_the_compiled_law(model: AnalyticModel) -> None:
    """singularity_potential='two_sided' changes the torque away from the locks on every path,
    by exactly -N^T A grad V_0 (the paths agree with each other)."""
    st = model.update(Q_REGULAR, np.zeros(6))  # |cos q3| = 0.64, |sin q5| = 0.71: beyond S_0 = 0.2
    target = MotionTarget(st.position, st.rotation)
    torques = {}
    for sided in ("one_sided", "two_sided"):
        for backend in BACKENDS:
            cfg = OSCConfig(task_axes=(0, 1, 2), singularity_gain=100.0, singularity_potential=sided)  # type: ignore[arg-type]
            ctrl = OperationalSpaceController(cfg, backend=backend)
            torques[sided, backend] = ctrl.compute(st, target).torque
            np.testing.assert_allclose(ctrl.compute_reference(st, target).torque, torques[sided, backend], atol=1e-9)
    for backend in BACKENDS:
        assert np.abs(torques["two_sided", backend] - torques["one_sided", backend]).max() > 1.0


# --------------------------------------------------------------------------- eq. 4.18-4.19


def test_eq_4_19_profiles_in_closed_form() -> None:
    for d in (-0.01, 0.0, 0.01, 0.025, 0.049, 0.05, 0.2):
        ratio = 1.0 - max(d, 0.0) / 0.05 if d < 0.05 else 0.0
        assert approach_damping(d, 80.0, 0.05) == pytest.approx(80.0 * ratio, abs=1e-12)
        assert approach_damping(d, 80.0, 0.05, 1) == pytest.approx(80.0 * ratio**2, abs=1e-12)
        assert approach_damping_gain(d, 80.0, 0.05, "quadratic") == pytest.approx(80.0 * ratio**2, abs=1e-12)
        x = max(d, 0.0) / 0.05
        parabolic = 80.0 * (1.0 - x * x) if d < 0.05 else 0.0
        assert approach_damping(d, 80.0, 0.05, 2) == pytest.approx(parabolic, abs=1e-12)
        assert approach_damping_gain(d, 80.0, 0.05, "parabolic") == pytest.approx(parabolic, abs=1e-12)
    # the two readings of the "second-order curve": flat at the threshold, flat at contact
    h = 1e-6
    assert approach_damping_gain(0.05 - h, 80.0, 0.05, "quadratic") < 1e-6 < approach_damping_gain(0.05 - h, 80.0, 0.05, "parabolic")
    assert 80.0 - approach_damping_gain(h, 80.0, 0.05, "parabolic") < 1e-6 < 80.0 - approach_damping_gain(h, 80.0, 0.05, "quadratic")
    with pytest.raises(ConfigError, match="profile"):
        approach_damping_gain(0.01, 80.0, 0.05, "cubic")


def _damping_calls(axes: str, profile: str) -> tuple[list, float, float, float]:
    """The extra F* handed to the OSC at every physics step of a Polishing episode's first 2 s
    (the call-by-call path), with the tool's height above the surface and its twist."""
    options = {"approach_damping_axes": axes, "approach_damping_profile": profile}
    env = JS10Env(task="Polishing", exact_plant=True, thesis_setting=True, physics_loop="per_step", **options)
    env.physics.fused = False
    calls = []
    original = env.controller.compute

    def spy(state, target, force=None, wrench=None, extra=None, null=None, dt=0.001, out=None):  # noqa: ANN001, ANN202
        calls.append((float(state.position[2]), state.twist[:3].copy(), None if extra is None else extra[:3].copy()))
        return original(state, target, force, wrench, extra, null, dt, out)

    env.controller.compute = spy  # type: ignore[method-assign]
    env.reset(seed=0)
    kd, threshold = 100.0, 0.08
    action = env.action_for(2500.0, 1.0, kd, 0.0, threshold)
    for _ in range(100):
        env.step(action)
    command = env.command  # the decoded action (the log-scaled eps_th round-trips to ~1e-16)
    assert command.kd_approach == pytest.approx(kd) and command.threshold == pytest.approx(threshold)
    return calls, env.task.surface_z, command.kd_approach, command.threshold


@pytest.mark.parametrize("axes", ["normal", "all"])
@pytest.mark.parametrize("profile", ["linear", "quadratic", "parabolic"])
def test_approach_damping_acts_on_the_chosen_axes_with_the_chosen_profile(axes: str, profile: str) -> None:
    """Eq. 4.18-4.19: F*_damping = -Kd(eps) Xdot on z only (default) or on every task axis (as
    printed), Kd(eps) by the chosen profile, checked against the closed form at every physics
    step inside the threshold (no after-impact gain here)."""
    calls, surface, kd, threshold = _damping_calls(axes, profile)
    inside = 0
    for z, twist, extra in calls:
        eps = z - surface
        if eps >= threshold:
            continue
        ratio = 1.0 - max(eps, 0.0) / threshold
        gain = {"linear": kd * ratio, "quadratic": kd * ratio**2, "parabolic": kd * (1.0 - (1.0 - ratio) ** 2)}[profile]
        if gain <= 0 or extra is None:
            continue
        inside += 1
        expected = -gain * twist if axes == "all" else np.array([0.0, 0.0, -gain * twist[2]])
        np.testing.assert_allclose(extra, expected, rtol=1e-12, atol=1e-12)
    assert inside > 100


@pytest.mark.skipif(not HAVE_NUMBA, reason="the compiled loop")
def test_printed_laws_give_the_same_episode_on_both_physics_paths() -> None:
    """thesis_literal (eq. 4.16, 4.18-4.19 on every axis, plain inverse, literal torque) and the
    quadratic profile: the compiled loop and the step-by-step path agree to the bit."""
    for kwargs in ({"thesis_literal": True}, {"approach_damping_profile": "quadratic"}):
        runs = []
        for loop in ("compiled", "per_step"):
            env = JS10Env(task="Polishing", physics_loop=loop, osc={"force_kp": 0.25, "force_ki": 30.0}, **kwargs)
            obs, _ = env.reset(seed=3)
            action = env.action_for(2500.0, 1.0, 100.0, 0.0, 0.05)
            trajectory = [obs]
            for _ in range(150):
                obs, reward, terminated, truncated, _ = env.step(action)
                trajectory.append(np.r_[obs, reward])
                if terminated or truncated:
                    break
            runs.append(np.concatenate(trajectory))
        np.testing.assert_array_equal(runs[0], runs[1])


# --------------------------------------------------------------------------- eq. 4.5


def _thesis_psp_scene(model: AnalyticModel, rng: np.random.Generator) -> tuple[Any, SphereObstacle, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """A regular pose near Q_REGULAR, a sphere (r 0.08 m) above link 4, and each thesis PSP's
    (position, translational Jacobian) from Pinocchio's frames."""
    q = Q_REGULAR + rng.uniform(-0.3, 0.3, 6)
    st = model.update(q, np.zeros(6))
    pm, pd = model.model, model.data
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    frames = {f: pm.getFrameId(f) for f in THESIS_PSP_FRAMES}
    jacobians = {f: (pd.oMf[i].translation.copy(), pin.getFrameJacobian(pm, pd, i, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]) for f, i in frames.items()}
    center = jacobians["link4"][0] + rng.uniform(-0.1, 0.1, 3) + np.array([0.0, 0.0, 0.2])
    return st, SphereObstacle(tuple(center), 0.08), jacobians


def _closed_form_gamma_o(
    st: Any, obstacle: SphereObstacle, jacobians: dict[str, tuple[np.ndarray, np.ndarray]], gain: float, influence: float,
    tool_jacobian: np.ndarray | None,
) -> tuple[np.ndarray, float]:  # fmt: skip
    """(Gamma_o of eq. 4.6 with -grad U_o of eq. 4.7 written out, the smallest PSP clearance): with
    each PSP's own Lambda_i = (J_i A^-1 J_i^T)^-1, or with the tool's for all (``tool_jacobian``)."""
    center = np.array(obstacle.center)
    expected, clearance = np.zeros(6), math.inf
    for p, jac in jacobians.values():
        offset = p - center
        f = np.linalg.norm(offset) - obstacle.radius
        clearance = min(clearance, f)
        if f < influence:
            inertia_jac = jac if tool_jacobian is None else tool_jacobian
            lam = np.linalg.inv(inertia_jac @ st.mass_matrix_inv @ inertia_jac.T)
            force = gain * (1.0 / f - 1.0 / influence) / f**2 * offset / np.linalg.norm(offset)
            expected += jac.T @ lam @ force
    return expected, clearance


def test_thesis_psps_are_the_joint_origins_and_the_tool_tip(spec: ArmSpec) -> None:
    """obstacle_points='thesis': the PSPs are the origins of joints 2-5 and the tool tip; the
    clearance and Gamma_o = sum J_i^T Lambda_i F*_psp_i (eq. 4.6) from Pinocchio's frames and the
    closed form of -grad U_o (eq. 4.7) written out here."""
    model = AnalyticModel(spec)
    assert [s.frame for s in thesis_points()] == list(THESIS_PSP_FRAMES)
    rng = np.random.default_rng(8)
    gain, influence = 1e-2, 0.3
    for _ in range(5):
        st, obstacle, jacobians = _thesis_psp_scene(model, rng)
        expected, clearance = _closed_form_gamma_o(st, obstacle, jacobians, gain, influence, None)
        potential = ObstaclePotential(model, thesis_points(), obstacle, gain, influence)
        torque = potential.torque(st)
        np.testing.assert_allclose(torque, expected, rtol=1e-7, atol=1e-9)
        points_list, _, _, worst, _ = potential.points(st)
        assert worst == pytest.approx(clearance, abs=1e-12)


def test_eq_4_6_tool_inertia_in_closed_form(spec: ArmSpec) -> None:
    """obstacle_inertia='tool': Gamma_o = sum_i J_i^T Lambda(X) F*_psp_i with one Lambda(X) =
    (J_v A^-1 J_v^T)^-1 of the tool frame for every PSP, written out here from Pinocchio's frame
    Jacobians and np.linalg.inv; on both the kernel's and the numpy path; and it differs from the
    PSP's own inertia wherever a PSP other than the tool is inside the influence."""
    model = AnalyticModel(spec)
    rng = np.random.default_rng(9)
    gain, influence = 1e-2, 0.3
    differs = 0
    for _ in range(5):
        st, obstacle, jacobians = _thesis_psp_scene(model, rng)
        expected, _ = _closed_form_gamma_o(st, obstacle, jacobians, gain, influence, jacobians["tool_tip"][1])
        tool_potential = ObstaclePotential(model, thesis_points(), obstacle, gain, influence, tool_inertia=True)
        np.testing.assert_allclose(tool_potential.torque(st), expected, rtol=1e-7, atol=1e-9)
        if HAVE_NUMBA:  # the numpy path too
            kernel_args, tool_potential.kernel_args = tool_potential.kernel_args, None
            np.testing.assert_allclose(tool_potential.torque(st), expected, rtol=1e-7, atol=1e-9)
            tool_potential.kernel_args = kernel_args
        own = ObstaclePotential(model, thesis_points(), obstacle, gain, influence).torque(st)
        differs += bool(np.abs(own - expected).max() > 1e-6 * np.abs(expected).max())
    assert differs == 5


def test_eq_4_6_readings_agree_at_the_tool_itself(spec: ArmSpec) -> None:
    """A PSP at the tool point has Lambda_i = Lambda(X): the two readings give the same Gamma_o."""
    model = AnalyticModel(spec)
    st = model.update(Q_REGULAR, np.zeros(6))
    obstacle = SphereObstacle(tuple(st.position + np.array([0.0, 0.05, 0.15])), 0.05)
    tool_only = [thesis_points()[-1]]
    assert tool_only[0].frame == "tool_tip"
    own = ObstaclePotential(model, tool_only, obstacle, 1e-2, 0.3).torque(st)
    tool = ObstaclePotential(model, tool_only, obstacle, 1e-2, 0.3, tool_inertia=True).torque(st)
    assert np.abs(own).max() > 1e-3
    np.testing.assert_allclose(tool, own, rtol=1e-9, atol=1e-12)


def test_obstacle_inertia_reaches_the_compiled_loop() -> None:
    """The option reaches both physics paths, which give the same episode, and changes it."""
    runs = {}
    for inertia in ("point", "tool"):
        for loop in ("auto", "per_step"):
            env = JS10Env(task="ObstacleCircling", obstacle_inertia=inertia, physics_loop=loop)
            obs, _ = env.reset(seed=5)
            action = env.action_for(2500.0, 1.0)
            trajectory = [obs]
            for _ in range(120):
                obs, _, terminated, truncated, _ = env.step(action)
                trajectory.append(obs)
                if terminated or truncated:
                    break
            runs[inertia, loop] = np.concatenate(trajectory)
    np.testing.assert_array_equal(runs["tool", "auto"], runs["tool", "per_step"])
    np.testing.assert_array_equal(runs["point", "auto"], runs["point", "per_step"])
    assert not np.array_equal(runs["point", "auto"], runs["tool", "auto"])
    with pytest.raises(ConfigError, match="obstacle_inertia"):
        EnvConfig(task="ObstacleCircling", obstacle_inertia="tcp")


def test_thesis_psps_reach_the_env() -> None:
    env = JS10Env(task="ObstacleCircling", obstacle_points="thesis")
    assert [s.frame for s in env.obstacle_potential.segments] == list(THESIS_PSP_FRAMES)  # type: ignore[union-attr]
    assert all(s.radius == 0.0 for s in env.obstacle_potential.segments)  # type: ignore[union-attr]
    default = JS10Env(task="ObstacleCircling")
    assert len(default.obstacle_potential.segments) > len(THESIS_PSP_FRAMES)  # type: ignore[union-attr]


# --------------------------------------------------------------------------- the preset and its inputs


def test_thesis_literal_selects_every_printed_law() -> None:
    cfg = EnvConfig(task="Polishing", thesis_literal=True, osc={"force_kp": 0.25})
    for name, value in THESIS_LITERAL_ENV.items():
        assert getattr(cfg, name) == value
    for name, value in THESIS_LITERAL_OSC.items():
        assert getattr(cfg.osc, name) == value
    assert cfg.osc.force_kp == 0.25  # gains stay the user's  # type: ignore[union-attr]
    env = JS10Env(task="Polishing", thesis_literal=True)
    assert env.controller.config.force_law == "printed" and env.physics.damp_all_axes
    assert not env.controller.config.compensate_null_space_bias and env.controller.config.inertia_inverse == "plain"


@pytest.mark.parametrize(
    "kwargs",
    [
        {"approach_damping_profile": "quadratic"},
        {"obstacle_points": "segments", "osc": {"force_law": "servo", "inertia_inverse": "robust", "compensate_null_space_bias": True}},
    ],
)
def test_thesis_literal_accepts_defaults_and_refuses_contradictions(kwargs: dict) -> None:
    if "approach_damping_profile" in kwargs:  # quadratic is not the printed eq. 4.19
        with pytest.raises(ConfigError, match="thesis_literal=True sets approach_damping_profile"):
            EnvConfig(task="Polishing", thesis_literal=True, **kwargs)
    else:  # defaults given explicitly cannot be told from no choice: the preset sets them
        cfg = EnvConfig(task="Polishing", thesis_literal=True, **kwargs)
        assert cfg.obstacle_points == "thesis" and cfg.osc.force_law == "printed"  # type: ignore[union-attr]


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"approach_damping_axes": "z"}, "approach_damping_axes"),
        ({"approach_damping_profile": 2}, "approach_damping_profile"),
        ({"obstacle_points": "joints"}, "obstacle_points"),
        ({"thesis_literal": "yes"}, "thesis_literal"),
        ({"osc": {"force_law": "literal"}}, "force_law"),
        ({"osc": {"singularity_potential": True}}, "singularity_potential"),
    ],
)
def test_printed_law_options_refuse_bad_values(kwargs: dict, name: str) -> None:
    with pytest.raises(ConfigError, match=name):
        EnvConfig(task="Polishing", **kwargs)


def test_an_episode_that_ends_early_is_not_a_success() -> None:
    """The literal torque without null-space bias sags FreeMotion's arm into the pedestal; the
    tracking up to then is within the success bound, but an episode that ends early is no success."""
    env = JS10Env(task="FreeMotion", thesis_setting=True, osc={"compensate_null_space_bias": False})
    env.reset(seed=0)
    action = env.action_for(2500.0)
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert terminated and info["termination"] == "collision_with_pedestal"
    assert info["episode_metrics"]["position_rmse_mm"] < 5.0  # within FreeMotion's bound so far
    assert info["is_success"] is False


# --------------------------------------------------------------------------- what the printed laws change


def _thesis_setting(variant: str, **env_kwargs: object) -> dict[str, float]:
    from js10_env.evaluation import evaluate

    record = evaluate(None, f"baseline:{variant}", episodes=1, env_kwargs={"thesis_setting": True, **env_kwargs})
    return {name: m["mean"] for name, m in record.metrics.items()}


def test_printed_polishing_laws_change_the_scores_as_docs_fidelity_says() -> None:
    """docs/fidelity.md, eq. 4.16 and 4.18-4.19 in the thesis setting (realistic plant): the
    printed force law holds the force at under half the default's RMSE; the damping on every axis
    multiplies the path error more than tenfold at the same impact; the quadratic profile touches
    more than 0.4 s sooner at an impact within 10 %."""
    default = _thesis_setting("polishing-eq4.19")
    force = _thesis_setting("polishing-eq4.16-printed")
    every_axis = _thesis_setting("polishing-eq4.19-printed")
    quadratic = _thesis_setting("polishing-eq4.19-quadratic")
    assert force["force_rmse_N"] < 0.5 * default["force_rmse_N"]
    assert force["path_rmse_mm"] < default["path_rmse_mm"]
    assert every_axis["path_rmse_mm"] > 10.0 * default["path_rmse_mm"]
    assert every_axis["impact_peak_N"] == pytest.approx(default["impact_peak_N"], rel=0.05)
    assert quadratic["time_to_contact_s"] < default["time_to_contact_s"] - 0.4
    assert quadratic["impact_peak_N"] == pytest.approx(default["impact_peak_N"], rel=0.1)


def test_thesis_psps_miss_the_forearm_at_the_default_reach_and_clear_it_tuned() -> None:
    """docs/fidelity.md, eq. 4.5: the joint origins are too far from the mid-forearm for the env's
    default potential (k_o 2e-3, f_0 0.15 m), which lets the forearm hit the sphere; tuned (the
    variant's k_o 5, f_0 0.3 m) they keep more clearance than the segment PSPs of obstacle-on."""
    untuned = _thesis_setting("obstacle-on-thesis-psps", obstacle_gain=2e-3, obstacle_influence=0.15)
    tuned = _thesis_setting("obstacle-on-thesis-psps")
    segments = _thesis_setting("obstacle-on")
    assert untuned["terminated"] == 1.0 and untuned["collision_count"] >= 1
    assert tuned["terminated"] == 0.0 and tuned["collision_count"] == 0
    assert tuned["min_clearance_mm"] > segments["min_clearance_mm"] + 10.0
