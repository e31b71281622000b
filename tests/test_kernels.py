"""The compiled kernels (js10_env.control.kernels) against numpy, Pinocchio and each other."""

import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from js10_env.arm import ArmSpec
from js10_env.control import kernels
from js10_env.control.osc import MotionTarget, OperationalSpaceController, OSCConfig
from js10_env.errors import ConfigError
from js10_env.model import AnalyticModel
from tests.conftest import random_states

pytestmark = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="numba is not installed")

FIELDS = ("position", "rotation", "twist", "jacobian", "jdot_qdot", "mass_matrix", "mass_matrix_inv", "coriolis", "gravity")


def test_invert_matches_numpy_and_flags_singular_matrices() -> None:
    rng = np.random.default_rng(0)
    for n in (1, 3, 6):
        for _ in range(20):
            a = rng.standard_normal((n, n)) + n * np.eye(n)
            inv, ok = kernels.invert(a)
            assert ok
            assert np.allclose(inv, np.linalg.inv(a), rtol=1e-12, atol=1e-12)
    singular = np.ones((3, 3))
    _, ok = kernels.invert(singular)
    assert not ok
    _, ok = kernels.invert(np.full((2, 2), np.nan))
    assert not ok


def test_symmetric_eigen_matches_eigh_and_reconstructs() -> None:
    rng = np.random.default_rng(1)
    for n in (3, 6):
        for _ in range(20):
            b = rng.standard_normal((n, n))
            a = b @ b.T
            a[0] *= 1e-9  # badly scaled, as Lambda^-1 near a singularity
            a[:, 0] *= 1e-9
            w, v = kernels.symmetric_eigen(a)
            assert np.allclose(w, np.linalg.eigvalsh(a), rtol=1e-10, atol=1e-14 * np.abs(a).max())
            assert np.allclose((v * w) @ v.T, a, rtol=0, atol=1e-12 * np.abs(a).max())
            assert np.allclose(v.T @ v, np.eye(n), atol=1e-12)


def test_log3_matches_pinocchio_and_is_a_logarithm_up_to_pi() -> None:
    """Equal to pin.log3 below pi - 1e-2; up to pi (where the axis sign is ambiguous at exactly
    pi) a logarithm to machine precision: exp3(log3(R)) = R with |log3(R)| the angle."""
    rng = np.random.default_rng(2)
    angles = np.concatenate((rng.uniform(0, np.pi, 300), [0.0, 1e-12, 1e-9, 1e-6, 1e-4, np.pi - 1e-2, np.pi - 1e-3, np.pi - 1e-6, np.pi]))
    for angle in angles:
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        r = pin.exp3(angle * axis)
        w = kernels.log3(r)
        assert np.allclose(pin.exp3(w), r, rtol=0, atol=1e-12), angle
        assert abs(np.linalg.norm(w) - angle) < 1e-9, angle
        if angle < np.pi - 1e-2:
            assert np.allclose(w, pin.log3(r), rtol=0, atol=1e-12), angle


def test_numba_and_numpy_model_backends_agree(spec: ArmSpec) -> None:
    fast, slow = AnalyticModel(spec, backend="numba"), AnalyticModel(spec, backend="numpy")
    for q, qd in random_states(100, seed=3):
        a, b = fast.update(q, qd), slow.update(q, qd)
        for name in FIELDS:
            x, y = getattr(a, name), getattr(b, name)
            assert np.allclose(x, y, rtol=1e-12, atol=1e-12 * (1.0 + np.abs(y).max())), name
        assert np.array_equal(a.mass_matrix, a.mass_matrix.T) and np.array_equal(a.mass_matrix_inv, a.mass_matrix_inv.T)


def test_kernel_takes_the_robust_inverse_at_the_elbow_and_wrist_locks(model: AnalyticModel) -> None:
    """At q3 = 90 deg and q5 = 0 the 6-axis Lambda^-1 is singular; the kernel's robust path
    (Jacobi eigenvalues) gives the numpy path's bounded Lambda and torque."""
    for q in ([0.1, -1.2, np.pi / 2, 0.2, 0.6, 0.1], [0.1, -1.2, 2.2, 0.2, 0.0, 0.1]):
        st = model.update(np.array(q), np.zeros(6))
        target = MotionTarget(st.position + np.array([0.05, 0.0, 0.05]), st.rotation @ pin.exp3(np.array([0.2, 0.0, 0.0])))
        fast = OperationalSpaceController(OSCConfig(), backend="numba").compute(st, target)
        slow = OperationalSpaceController(OSCConfig(), backend="numpy").compute(st, target)
        lambda_inv = st.jacobian @ st.mass_matrix_inv @ st.jacobian.T
        assert np.linalg.eigvalsh(lambda_inv)[0] < OSCConfig().inverse_floor  # the robust branch
        assert np.allclose(fast.lam, slow.lam, rtol=1e-7, atol=1e-7 * np.abs(slow.lam).max())
        assert np.allclose(fast.torque, slow.torque, rtol=0, atol=1e-7 * (1.0 + np.abs(slow.torque).max()))


def test_backend_argument_is_checked(spec: ArmSpec) -> None:
    with pytest.raises(ConfigError, match="backend"):
        OperationalSpaceController(backend="cuda")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="backend"):
        AnalyticModel(spec, backend="fortran")


def test_without_numba_everything_falls_back_to_numpy() -> None:
    code = (
        "import numpy as np\n"
        "from js10_env.arm import ArmSpec\n"
        "from js10_env.model import AnalyticModel\n"
        "from js10_env.control.osc import OperationalSpaceController, MotionTarget\n"
        "m = AnalyticModel(ArmSpec.js10()); c = OperationalSpaceController()\n"
        "st = m.update(np.radians([0, -60, 130, 0, -45, 0]), np.zeros(6))\n"
        "out = c.compute(st, MotionTarget(st.position + 0.01, st.rotation))\n"
        "print(m.backend, c.backend, bool(np.isfinite(out.torque).all()))\n"
    )
    env = dict(os.environ, JS10_NO_NUMBA="1")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert result.stdout.split() == ["numpy", "numpy", "True"]


def test_sliding_friction_and_wrench_rotation_kernels_match_numpy() -> None:
    rng = np.random.default_rng(4)
    for _ in range(50):
        velocity, point, com = rng.standard_normal(6), rng.standard_normal(3), rng.standard_normal(3)
        normal = rng.standard_normal(3)
        normal /= np.linalg.norm(normal)
        mu, fn, slip = 0.3, 7.0, 0.005
        xfrc = rng.standard_normal(6)
        expected = xfrc.copy()
        v_point = velocity[3:] + np.cross(velocity[:3], point - com)
        v_t = v_point - normal * normal.dot(v_point)
        force = -mu * fn * v_t / np.sqrt(v_t.dot(v_t) + slip**2)
        expected[:3] += force
        expected[3:] += np.cross(point - com, force)
        kernels.add_sliding_friction(velocity, point, com, normal, mu, fn, slip, xfrc)
        assert np.allclose(xfrc, expected, rtol=1e-13, atol=1e-13)
        rot = pin.exp3(rng.standard_normal(3))
        data = rng.standard_normal(8)
        tare, noise = rng.standard_normal(6), rng.standard_normal(6)
        out = np.empty(6)
        kernels.rotate_wrench(rot.reshape(-1), data, 1, 5, tare, noise, out)
        assert np.allclose(out, np.concatenate((rot @ data[1:4], rot @ data[5:8])) - tare + noise, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
def test_surface_contacts_and_friction_match_mj_contact_force(cone: str) -> None:
    """The plant's contact scan (kernels.surface_contact_friction, or its numpy twin) finds the
    pad-workpiece contacts with the normal forces of ``mj_contactForce`` (elliptic cone: the
    efc force at the contact's address; pyramidal, with condim 3: the sum of the pyramid's
    edges), and sets the pad's xfrc_applied to mu F_n against the sliding of each."""
    import mujoco

    from js10_env.env import JS10Env

    env = JS10Env(task="Polishing")
    env.reset(seed=2)
    action = env.action_for(2500.0, 1.0, 100.0, 0.0, 0.05)
    while env.normal_force <= 0.0:
        env.step(action)
    for _ in range(5):  # sliding along the path
        env.step(action)
    plant = env.plant
    m, d = plant.model, plant.data
    if cone == "pyramidal":
        m.opt.cone = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
        m.geom_condim[plant._friction_geoms[0]] = 3  # the workpiece's (it has the contact's priority)
        plant._pyramidal = True
    plant.forward()
    contacts = plant.surface_contacts
    assert contacts and plant.n_surface_contacts == len(contacts)
    if cone == "pyramidal":
        assert all(int(d.contact.dim[i]) == 3 for i, _ in contacts)
    result = np.zeros(6)
    expected_xfrc = np.zeros(6)
    velocity = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, int(mujoco.mjtObj.mjOBJ_BODY), plant._pad_body, velocity, 0)
    com = d.xipos[plant._pad_body]
    sf = plant.surface_friction
    for i, normal_force in contacts:
        mujoco.mj_contactForce(m, d, i, result)
        assert normal_force == result[0]
        if normal_force > 0:
            point, normal = d.contact.pos[i], d.contact.frame[i, :3]
            v_point = velocity[3:] + np.cross(velocity[:3], point - com)
            v_t = v_point - normal * normal.dot(v_point)
            force = -sf.mu * normal_force * v_t / np.sqrt(v_t.dot(v_t) + sf.slip_velocity**2)
            expected_xfrc[:3] += force
            expected_xfrc[3:] += np.cross(point - com, force)
    assert plant.surface_normal_force == pytest.approx(sum(f for _, f in contacts), rel=1e-15)
    assert plant.surface_normal_force > 0.0
    np.testing.assert_allclose(d.xfrc_applied[plant._pad_body], expected_xfrc, rtol=1e-12, atol=1e-12)
    m.geom_pos[plant._friction_geoms[1]] += [0.0, 0.0, 0.5]  # lift the pad off: no contact, no friction
    plant.forward()
    assert plant.n_surface_contacts == 0 and plant.surface_normal_force == 0.0
    assert not np.any(d.xfrc_applied[plant._pad_body])


def test_obstacle_psp_kernel_equals_the_numpy_psps_and_eq_4_6_torque() -> None:
    """The kernel's own chain kinematics give the same PSP clearance, speed and Gamma_o as the
    env's Pinocchio-frame PSPs and obstacle_avoidance_torque, near and far from the sphere."""
    from js10_env.control.osc import obstacle_avoidance_torque
    from js10_env.env import JS10Env

    env = JS10Env(task="ObstacleCircling")
    env.reset(seed=3)
    potential = env.obstacle_potential
    assert potential is not None and potential.kernel_args is not None
    rng = np.random.default_rng(5)
    active = 0
    for _ in range(200):
        q = env.task.q_seed + rng.uniform(-0.8, 0.8, 6)
        st = env.model.update(q, rng.uniform(-1, 1, 6))
        torque, worst, fastest = potential.kernel(st, True)
        _, _, _, worst_np, fastest_np = potential.points(st)
        assert worst == pytest.approx(worst_np, abs=1e-12) and fastest == pytest.approx(fastest_np, rel=1e-12, abs=1e-12)
        points, jacs, radii, _, _ = potential.points(st, within=env.obstacle_influence)
        expected = np.zeros(6)
        if points:
            expected = obstacle_avoidance_torque(points, jacs, radii, st.mass_matrix_inv, env.task.obstacle, env.obstacle_gain, env.obstacle_influence)[0]
        active += bool(np.any(expected))
        assert np.allclose(torque, expected, rtol=0, atol=1e-12 * (1.0 + np.abs(expected).max()))
    assert active > 20  # the potential acted in a good share of the states


EPISODE_CODE = """
import json
from js10_env.env import JS10Env
out = {}
for task, gains in (("ObstacleCircling", (2500.0, 1.0)), ("Polishing", (2500.0, 1.0, 100.0, 0.0, 0.05))):
    env = JS10Env(task=task)
    env.reset(seed=5)
    action = env.action_for(*gains)
    while True:
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    out[task] = info["episode_metrics"]
print(json.dumps(out))
"""


def test_compiled_and_numpy_paths_give_the_same_episodes() -> None:
    """Whole ObstacleCircling and Polishing episodes (PSPs, pad friction, F/T, force control)
    with the kernels and with JS10_NO_NUMBA=1 agree on every metric."""
    import json

    runs = []
    for flag in ("0", "1"):
        env = dict(os.environ, JS10_NO_NUMBA=flag)
        result = subprocess.run([sys.executable, "-c", EPISODE_CODE], capture_output=True, text=True, env=env, check=True)
        runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
    fast, slow = runs
    for task, metrics in fast.items():
        for name, value in metrics.items():
            assert value == pytest.approx(slow[task][name], rel=1e-6, abs=1e-9, nan_ok=True), (task, name)


def test_update_compute_and_ft_into_reused_outputs_match_fresh_ones(spec: ArmSpec) -> None:
    """``AnalyticModel.update(out=)``, ``compute(out=)`` and ``ft_wrench_world(out=)`` (the env's
    physics loop reuses its outputs) give the same values as fresh outputs, on both backends."""
    from js10_env.control.osc import ForceTarget
    from js10_env.plant import Plant

    rng = np.random.default_rng(4)
    for backend in ["numba", "numpy"] if kernels.HAVE_NUMBA else ["numpy"]:
        model = AnalyticModel(spec, backend=backend)
        ctrl = OperationalSpaceController(OSCConfig(task_axes=(0, 1, 2, 3, 4, 5)), backend=backend)
        reused, out = model.update(np.zeros(6), np.zeros(6)), None
        for _ in range(3):
            q, qd = rng.uniform(-1.0, 1.0, 6), rng.uniform(-0.5, 0.5, 6)
            fresh = model.update(q, qd)
            same = model.update(q, qd, out=reused)
            assert same is reused
            for name in ("q", "qd", "position", "rotation", "twist", "jacobian", "jdot_qdot", "mass_matrix", "mass_matrix_inv", "coriolis", "gravity"):
                np.testing.assert_array_equal(getattr(reused, name), getattr(fresh, name))
            target = MotionTarget(fresh.position + 0.01, np.eye(3), np.zeros(6), np.zeros(6))
            force = ForceTarget(np.eye(3), (False, False, True), np.array([0.0, 0.0, -5.0, 0.0, 0.0, 0.0]))
            wrench = rng.normal(0.0, 1.0, 6)
            ctrl.reset()
            expected = ctrl.compute(fresh, target, force, wrench)
            ctrl.reset()
            result = ctrl.compute(reused, target, force, wrench, out=out)
            assert out is None or result is out
            out = result
            for name in ("torque", "f_star", "null_torque", "lam", "error"):
                np.testing.assert_array_equal(getattr(out, name), getattr(expected, name))
    plant = Plant(spec)
    plant.reset(rng.uniform(-1.0, 1.0, 6))
    buffer, tare, noise = np.zeros(6), rng.normal(0.0, 1.0, 6), rng.normal(0.0, 1.0, 6)
    assert plant.ft_wrench_world(tare, noise, out=buffer) is buffer
    np.testing.assert_array_equal(buffer, plant.ft_wrench_world(tare, noise))


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="the fused step is the compiled path")
@pytest.mark.parametrize(
    ("task", "kwargs", "gains"),
    [
        ("Polishing", {}, (2500.0, 1.0, 100.0, 20.0, 0.03)),
        ("ObstacleCircling", {"obstacle_gain": 1e-2, "joint_limit_gain": 200.0}, (2500.0, 1.0)),
        ("FreeMotion", {"task_dof": 6}, (2500.0, 1.0)),
    ],
)
def test_fused_physics_step_equals_the_step_by_step_path_to_the_bit(task: str, kwargs: dict, gains: tuple) -> None:
    """kernels.physics_step (model terms, F/T, impact latch, eq. 4.18-4.19, OSC, bookkeeping in
    one call on the env's workspace record) gives the same episode as the env's call-by-call
    path: observations, rewards, metrics and the per-physics-step trace."""
    from js10_env.env import JS10Env

    episodes, traces = [], []
    for fused in (True, False):
        env = JS10Env(task=task, record_trace=True, **kwargs)
        assert env.physics.fused
        env.physics.fused = fused
        obs, _ = env.reset(seed=9)
        action = env.action_for(*gains)
        observations, rewards = [obs], []
        while True:
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                break
        episodes.append((np.array(observations), rewards, info["episode_metrics"]))
        traces.append(env.trace)
    (o1, r1, m1), (o2, r2, m2) = episodes
    assert traces[0].keys() == traces[1].keys()
    for name in traces[0]:  # the per-physics-step trace too (F/T reading, torques, ...)
        np.testing.assert_array_equal(traces[0][name], traces[1][name], err_msg=name)
    np.testing.assert_array_equal(o1, o2)
    assert r1 == r2
    assert m1 == pytest.approx(m2, rel=0, abs=0, nan_ok=True)
    if task == "Polishing":
        assert m1["impact_peak_N"] > 5.0  # the episode made contact (the latch and eq. 4.18 acted)


def test_kernel_inputs_need_the_compiled_law() -> None:
    ctrl = OperationalSpaceController(OSCConfig(task_axes=(0, 1, 2)), backend="numpy")
    assert not ctrl.compiled
    with pytest.raises(ConfigError, match="kernel_inputs"):
        ctrl.kernel_inputs(None, 0.001)
    if kernels.HAVE_NUMBA:
        fast = OperationalSpaceController(OSCConfig(task_axes=(0, 1, 2)), backend="numba")
        kp, kv, omega, omega_bar, wrench_d, integral, flags, params = fast.kernel_inputs(None, 0.001)
        assert flags[0] == 0 and omega.shape == (3, 3) and kp.shape == (3,)


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="compiled kernel")
def test_joint_limit_kernel_equals_the_numpy_potential(spec: ArmSpec) -> None:
    from js10_env.control.osc import joint_limit_torque

    model = AnalyticModel(spec)
    lower, upper = np.array(model.model.lowerPositionLimit), np.array(model.model.upperPositionLimit)
    rng = np.random.default_rng(3)
    acting = 0
    for _ in range(50):
        q = rng.uniform(lower, upper)
        mass = model.update(q, np.zeros(6)).mass_matrix
        for gain, margin in ((0.0, 0.4), (200.0, 0.4), (50.0, 1.5)):
            want = joint_limit_torque(q, mass, lower, upper, gain, margin)
            got = kernels.joint_limit_null_torque(q, mass, lower, upper, gain, margin)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
            acting += bool(np.any(want != 0))
    assert acting > 20  # the potential acted in many of the cases


@pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="compiled kernel")
@pytest.mark.parametrize("in_plane", [False, True])
def test_policy_step_records_equal_the_numpy_batch(in_plane: bool) -> None:
    rng = np.random.default_rng(4)
    positions, reference = rng.normal(0, 0.3, (20, 3)), rng.normal(0, 0.3, (20, 3))
    torques, limit = rng.normal(0, 200.0, (20, 6)), np.array([400.0, 400.0, 200.0, 60.0, 60.0, 40.0])
    done = 17
    error, effort, peak = kernels.policy_step_records(positions, reference, torques, limit, in_plane, done)
    diff = (positions - reference)[:done, : 2 if in_plane else 3]
    np.testing.assert_allclose(error, np.sqrt(np.einsum("ij,ij->i", diff, diff)), rtol=1e-15)
    scaled = torques[:done] / limit
    np.testing.assert_allclose(effort, np.einsum("ij,ij->i", scaled, scaled), rtol=1e-15)
    np.testing.assert_array_equal(peak, np.abs(torques[:done]).max(axis=1))


def test_chain_terms_ignores_what_its_scratch_holds(model: AnalyticModel) -> None:
    """chain_terms (the physics loop's allocation-free model terms) writes each working value
    before it reads it: a scratch array of NaN or of random numbers gives the terms of a zeroed
    scratch to the bit, and they match Pinocchio's."""
    from js10_env.chain import chain_scratch_size, chain_terms

    rng = np.random.default_rng(12)
    chain = model.chain
    assert chain is not None
    n = model.nv
    for q, qd in random_states(5, seed=12):
        expected = (np.empty((4, 4)), np.empty((6, n)), np.empty((n, n)), np.empty(n), np.empty(n), np.empty(6))
        chain_terms(q, qd, *chain.args(), *expected, np.zeros(chain_scratch_size(n)))
        for fill in (np.nan, None):
            scratch = np.full(chain_scratch_size(n), np.nan) if fill is not None else rng.normal(0.0, 1e3, chain_scratch_size(n))
            got = tuple(np.full_like(a, np.nan) for a in expected)
            chain_terms(q, qd, *chain.args(), *got, scratch)
            for a, b in zip(expected, got, strict=True):
                np.testing.assert_array_equal(a, b)
        pinocchio_mass = model._pinocchio_terms(q, qd)[2]
        np.testing.assert_allclose(np.triu(expected[2]), np.triu(pinocchio_mass), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    ("task", "kwargs"),
    [
        ("Polishing", {}),
        ("Polishing", {"thesis_literal": True}),
        ("FreeMotion", {"task_dof": 6}),
        ("SingularApproach", {}),
        ("ObstacleCircling", {"obstacle_gain": 1e-2, "joint_limit_gain": 200.0}),
        ("ObstacleCircling", {"obstacle_points": "thesis", "obstacle_inertia": "tool", "obstacle_gain": 4.0, "obstacle_influence": 0.6}),
    ],
)
def test_physics_loop_ignores_what_its_scratch_holds(task: str, kwargs: dict) -> None:
    """The compiled physics loop's working arrays (the model terms', A^-1's and the OSC's scratch
    in the env's workspace records) carry nothing from one physics step to the next: an env whose
    scratch is overwritten with NaN or with random numbers before every env step gives the
    untouched env's episode to the bit (the printed laws too: the plain inverse, eq. 4.16 as
    printed)."""
    from js10_env.env import JS10Env

    rng = np.random.default_rng(5)
    episodes = []
    for poison in (None, "nan", "random"):
        env = JS10Env(task=task, **kwargs)
        physics = env.physics
        assert physics.fused and physics._loop is not None
        workspace, terms = physics.workspace, physics._loop["terms"]
        fields = [workspace["osc_scratch"], workspace["inverse_scratch"], terms["chain_scratch"]]
        obs, _ = env.reset(seed=21)
        action_rng = np.random.default_rng(3)
        observations, rewards = [obs], []
        for _ in range(60):
            for field in fields if poison else ():
                field[...] = np.nan if poison == "nan" else rng.normal(0.0, 1e3, field.shape)
            obs, reward, terminated, truncated, _ = env.step(action_rng.uniform(-1.0, 1.0, env.action_space.shape))
            observations.append(obs)
            rewards.append(reward)
            if terminated or truncated:
                break
        episodes.append((np.array(observations), np.array(rewards)))
    for observations, rewards in episodes[1:]:
        np.testing.assert_array_equal(observations, episodes[0][0])
        np.testing.assert_array_equal(rewards, episodes[0][1])
