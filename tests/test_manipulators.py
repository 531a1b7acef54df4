"""Mobile manipulators: the arm's kinematics against closed forms and pinocchio, the
product space's metric and inverses, solutions re-checked independently, derivatives."""

from __future__ import annotations

import json

import jax
import jax.numpy as jnp
import numpy as np
import pinocchio as pin
import pytest
from helpers import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

import endoik as ek
from endoik.common.errors import InputError
from endoik.inverses.right import ClosedFormExtendedInverse, Pseudoinverse
from endoik.manipulators.arm import Arm
from endoik.manipulators.arm import shipped_urdf as urdf_path
from endoik.manipulators.augmenting import ManipulatorScaling, free_joints_at
from endoik.manipulators.basis import ManipulatorBasis
from endoik.manipulators.check import check_solution
from endoik.manipulators.measures import measures
from endoik.manipulators.system import MobileManipulator, rotation_vector
from endoik.model import kinematics
from endoik.model.bases import FourierBasis
from endoik.robots import registry
from endoik.robots.manipulators import NAMES, manipulator

angles = st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6)


# -- the arm ------------------------------------------------------------------------


@settings(max_examples=25)
@given(angles)
def test_planar_arm_is_the_closed_form(x):
    """x = Σ l_i cos(θ_1 + … + θ_i), y = Σ l_i sin(…) for revolute joints; a prismatic
    joint lengthens its own link."""
    lengths = (0.5, 0.4, 0.3)
    arm = Arm.planar_chain(lengths, kinds=("revolute", "prismatic", "revolute"))
    q = np.asarray(x[:3])
    angle = np.cumsum([q[0], 0.0, q[2]])
    reach = np.array([lengths[0], lengths[1] + q[1], lengths[2]])
    want = np.array([np.sum(reach * np.cos(angle)), np.sum(reach * np.sin(angle)), 0.0])
    np.testing.assert_allclose(np.asarray(arm.tool(q))[:3, 3], want, atol=1e-12)


def _dh_product(rows, q):
    """The textbook product of Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i), written out here."""
    T = np.eye(4)
    for (a, alpha, d, theta), qi in zip(rows, q, strict=True):
        ct, st_, ca, sa = np.cos(theta + qi), np.sin(theta + qi), np.cos(alpha), np.sin(alpha)
        Rz = np.array([[ct, -st_, 0, 0], [st_, ct, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
        Tz = np.eye(4)
        Tz[2, 3] = d
        Tx = np.eye(4)
        Tx[0, 3] = a
        Rx = np.array([[1, 0, 0, 0], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]])
        T = T @ Rz @ Tz @ Tx @ Rx
    return T


PUMA_LIKE = [
    (0.0, np.pi / 2, 0.4, 0.0),
    (0.43, 0.0, 0.0, 0.0),
    (0.02, -np.pi / 2, 0.15, 0.0),
    (0.0, np.pi / 2, 0.43, 0.0),
    (0.0, -np.pi / 2, 0.0, 0.0),
    (0.0, 0.0, 0.06, 0.0),
]


@settings(max_examples=25)
@given(angles)
def test_dh_arm_is_the_dh_product(x):
    arm = Arm.denavit_hartenberg(PUMA_LIKE)
    np.testing.assert_allclose(
        np.asarray(arm.tool(np.asarray(x))), _dh_product(PUMA_LIKE, x), atol=1e-12
    )
    assert not arm.planar


@settings(max_examples=25)
@given(angles)
def test_urdf_arm_matches_pinocchio(x):
    """The JAX kinematics of the shipped URDF against pinocchio's, frame by frame."""
    arm = Arm.from_urdf(str(urdf_path()), tip_frame="tool0")
    model = pin.buildModelFromUrdf(str(urdf_path()))
    data = model.createData()
    q = np.asarray(x)
    pin.framesForwardKinematics(model, data, q)
    ours = np.asarray(arm.frames(q))
    for i in range(1, model.njoints):
        np.testing.assert_allclose(ours[i - 1], data.oMi[i].homogeneous, atol=1e-12)
    np.testing.assert_allclose(
        ours[-1], data.oMf[model.getFrameId("tool0")].homogeneous, atol=1e-12
    )
    assert arm.lower.tolist() == list(model.lowerPositionLimit)


def test_rotation_vector_is_pinocchios_log_and_smooth_at_identity():
    rng = np.random.default_rng(3)
    for _ in range(20):
        w = rng.normal(size=3)
        w *= rng.uniform(0.0, 3.0) / np.linalg.norm(w)
        R = pin.exp3(w)
        np.testing.assert_allclose(
            np.asarray(rotation_vector(jnp.asarray(R))), pin.log3(R), atol=1e-9
        )
    grad = jax.jacfwd(
        lambda v: rotation_vector(
            jnp.eye(3) + jnp.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
        )
    )(jnp.zeros(3))
    np.testing.assert_allclose(np.asarray(grad), np.eye(3), atol=1e-12)


def test_bad_arms_are_refused():
    with pytest.raises(InputError, match="lengths"):
        Arm.planar_chain(())
    with pytest.raises(InputError, match="joints"):
        Arm.planar_chain((1.0,), kinds=("ball",))
    with pytest.raises(InputError, match="limits"):
        Arm.planar_chain((1.0,), limits=[(1.0, -1.0)])
    with pytest.raises(InputError, match="dh"):
        Arm.denavit_hartenberg([(1.0, 0.0)])
    with pytest.raises(InputError, match="urdf"):
        Arm.from_urdf("no-such-file.urdf")


# -- the product space -----------------------------------------------------------------


def test_basis_is_the_product_space():
    platform = FourierBasis((1, 2), T=2.0)
    basis = ManipulatorBasis(platform, 3, input_weights=(2.0, 0.5), joint_weights=(1.0, 4.0, 9.0))
    assert basis.size == platform.size + 3 and basis.labels[-3:] == ("x1", "x2", "x3")
    g = basis.gram()
    np.testing.assert_allclose(np.diag(g)[:3], 2.0 * np.diag(platform.gram())[:3])
    np.testing.assert_allclose(np.diag(g)[3:8], 0.5 * np.diag(platform.gram())[3:8])
    np.testing.assert_allclose(g[8:, 8:], np.diag([1.0, 4.0, 9.0]))
    # Each joint's function is 1/T: its coefficient is what its integrator reaches at T.
    t = np.linspace(0.0, 2.0, 7)
    np.testing.assert_allclose(basis.block(t, 3), np.full((7, 1), 0.5))
    with pytest.raises(InputError, match="joint_weights"):
        ManipulatorBasis(platform, 2, joint_weights=(1.0, -1.0))


@pytest.fixture(scope="module")
def three_link():
    mm = manipulator("unicycle-3link")
    basis = mm.basis(joint_weights=(1.0, 2.0, 3.0))
    problem = mm.problem(np.zeros(3), [1.5, 1.0], basis)
    return mm, basis, problem, mm.initial_configuration(basis)


def test_joint_states_reach_their_coefficients(three_link):
    mm, basis, problem, lam = three_link
    t, q, _ = kinematics.trajectory(problem, jnp.asarray(lam))
    np.testing.assert_allclose(np.asarray(q)[-1, 3:], lam[-3:], atol=1e-14)
    # and the output is the arm's tool on the platform's pose at T
    qT = np.asarray(q)[-1]
    x = mm.joint_positions(qT[3:])
    np.testing.assert_allclose(
        kinematics.endpoint(problem, jnp.asarray(lam)),
        np.asarray(mm.end_effector(qT[:3], x)),
        atol=1e-14,
    )
    # the coordinates keep every joint within its limits, and invert
    z = np.linspace(-10.0, 10.0, 101)[:, None] * np.ones(3)
    xs = mm.joint_positions(z)
    assert np.all(xs >= mm.arm.lower) and np.all(xs <= mm.arm.upper)
    np.testing.assert_allclose(mm.joint_positions(mm.joint_coordinates(xs[7])), xs[7])


def test_jacobian_against_differences_and_autodiff(three_link):
    _, _, problem, lam = three_link
    lam = jnp.asarray(lam)
    _, J = kinematics.endpoint_and_jacobian(problem, lam)
    auto = jax.jacfwd(lambda v: kinematics.endpoint(problem, v))(lam)
    h = 1e-6
    fd = np.stack(
        [
            (
                np.asarray(kinematics.endpoint(problem, lam + h * e))
                - np.asarray(kinematics.endpoint(problem, lam - h * e))
            )
            / (2 * h)
            for e in np.eye(lam.size)
        ],
        axis=1,
    )
    np.testing.assert_allclose(J, auto, atol=1e-12)
    np.testing.assert_allclose(J, fd, atol=1e-8)
    # the arm's block is ∂k/∂x, the platform does not see the joints
    arm = jax.jacfwd(
        lambda x: problem.system.output(
            jnp.concatenate(
                [jnp.asarray(np.asarray(kinematics.trajectory(problem, lam)[1])[-1, :3]), x]
            )
        )
    )(lam[-3:])
    np.testing.assert_allclose(J[:, -3:], arm, atol=1e-12)


def test_pseudoinverse_is_minimal_in_the_product_metric(three_link):
    """J J# = I, and J#η is M-orthogonal to ker J: the shortest step in ⟨·,·⟩_M."""
    _, basis, problem, lam = three_link
    J = np.asarray(kinematics.jacobian(problem, jnp.asarray(lam)))
    Jsharp = np.asarray(Pseudoinverse()(problem, lam, jnp.asarray(J)).matrix)
    np.testing.assert_allclose(J @ Jsharp, np.eye(2), atol=1e-12)
    M = basis.gram()
    null = np.linalg.svd(J)[2][2:].T
    np.testing.assert_allclose(Jsharp.T @ M @ null, 0.0, atol=1e-12)
    eta = np.array([0.3, -0.2])
    step = Jsharp @ eta
    rng = np.random.default_rng(0)
    for _ in range(10):
        other = step + null @ rng.normal(size=null.shape[1])
        assert other @ M @ other > step @ M @ step
    # A heavy joint moves less: the weights shape the step.
    heavy = basis.__class__(basis.platform, 3, joint_weights=(1.0, 1.0, 1e7))
    heavy_problem = problem.replace(basis=heavy)
    J2 = kinematics.jacobian(heavy_problem, jnp.asarray(lam))
    step2 = np.asarray(Pseudoinverse()(heavy_problem, lam, J2).matrix) @ eta
    assert abs(step2[-1]) < 1e-3 * abs(step[-1])


def test_extended_map_identity_and_annihilation(three_link):
    mm = manipulator("unicycle-6dof")
    basis = mm.basis()
    problem = mm.problem(np.zeros(3), [1.0, 0.8, 0.7], basis)
    lam = mm.initial_configuration(basis)
    free = free_joints_at(problem, lam, 1)
    H = ManipulatorScaling.create(basis, 3, free)
    assert len(H(jnp.asarray(lam))) == basis.size - 3
    DH = np.asarray(jax.jacfwd(H)(jnp.asarray(lam)))
    F = np.asarray(H.kernel(jnp.asarray(lam)))
    np.testing.assert_allclose(DH @ F, 0.0, atol=1e-12)
    inv = ClosedFormExtendedInverse(H)
    J = kinematics.jacobian(problem, jnp.asarray(lam))
    out = inv(problem, lam, J)
    np.testing.assert_allclose(np.asarray(J @ out.matrix), np.eye(3), atol=1e-10)
    np.testing.assert_allclose(DH @ np.asarray(out.matrix), 0.0, atol=1e-10)
    assert abs(float(out.measure)) > 1e-3  # the free joint complements the platform
    with pytest.raises(InputError, match="free_joints"):
        ManipulatorScaling.create(basis, 3, (0, 1))


# -- solutions, checked independently ---------------------------------------------------


CASES = {"unicycle-3link": [1.5, 1.0], "car-2link": [1.0, 1.5], "unicycle-6dof": [1.0, 0.8, 0.7]}


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("inverse", ["pseudo", "extended"])
def test_converged_solutions_hold_in_fact(name, inverse):
    """Re-integrated by DOP853, the tool recomputed by pinocchio: within tol of the target."""
    from endoik.apps.manipulator_solve import manipulator_inverse

    mm = manipulator(name)
    basis = mm.basis()
    q0 = np.zeros(mm.platform.n_states)
    problem = mm.problem(q0, CASES[name], basis)
    lam0 = mm.initial_configuration(basis)
    solver = ek.JacobianIK(manipulator_inverse(inverse, problem, lam0, 1e-6), gamma=0.5)
    sol = ek.solve(problem, solver, lam0)
    assert sol.status == ek.Status.CONVERGED
    check = check_solution(mm, basis, q0, sol.lam, CASES[name], 1e-6)
    assert check.holds and check.error < 1e-6
    if inverse == "extended":  # the held joints keep their posture (H is linear in them);
        H = solver.inverse.augmenting_map  # the scaled coefficients drift by the Euler steps
        held = [j for j, c in zip(H.quotient, H.scale_by, strict=True) if c < 0]
        np.testing.assert_allclose(np.asarray(sol.lam)[held], lam0[held], atol=1e-12)
        np.testing.assert_allclose(H(sol.lam), H(jnp.asarray(lam0)), rtol=1e-3)


def test_the_check_sees_a_wrong_answer(three_link):
    mm, basis, _, lam = three_link
    check = check_solution(mm, basis, np.zeros(3), lam, [1.5, 1.0], 1e-6)
    assert not check.holds and check.error > 0.1
    free = MobileManipulator(mm.platform, mm.arm, mm.mount, joint_limits=False)
    wild = np.array(lam)
    wild[-1] = 3.0  # with the limits only checked: beyond the joint's limit of 2.8
    assert not check_solution(free, basis, np.zeros(3), wild, [0.0, 0.0], 10.0).limits_hold
    assert check_solution(mm, basis, np.zeros(3), wild, [0.0, 0.0], 10.0).limits_hold


def test_batch_of_targets_and_its_derivative():
    """A batch solves under vmap; with the extended inverse the solution is a function of the
    target, and its jacfwd agrees with central differences."""
    from endoik.apps.manipulator_solve import manipulator_inverse

    mm = manipulator("unicycle-3link")
    basis = mm.basis()
    lam0 = mm.initial_configuration(basis)
    targets = np.array([[1.5, 1.0], [1.2, 0.6], [0.9, 1.3], [1.7, 0.2]])
    batch = mm.problem(np.zeros(3), targets, basis)
    one = mm.problem(np.zeros(3), targets[0], basis)
    solver = ek.JacobianIK(manipulator_inverse("extended", one, lam0, 1e-6), gamma=1.0, tol=1e-12)
    sols = ek.solve(batch, solver, lam0)
    assert np.all(np.asarray(sols.status) == ek.Status.CONVERGED.value)
    f = jax.jit(lambda y: ek.solve(one.replace(target=y), solver, lam0).lam)
    y = jnp.asarray(targets[1])
    exact = np.asarray(jax.jacfwd(f)(y))
    h = 1e-6
    fd = np.stack(
        [(np.asarray(f(y + h * e)) - np.asarray(f(y - h * e))) / (2 * h) for e in np.eye(2)], axis=1
    )
    assert np.max(np.abs(exact - fd)) <= 1e-6 * max(1.0, np.max(np.abs(fd)))


def test_manipulability_is_the_metric_determinant(three_link):
    _, basis, problem, lam = three_link
    J = np.asarray(kinematics.jacobian(problem, jnp.asarray(lam)))
    A = J @ np.linalg.inv(basis.gram()) @ J.T
    m = measures(problem, lam)
    np.testing.assert_allclose(float(m.manipulability), np.sqrt(np.linalg.det(A)), rtol=1e-10)
    ev = np.linalg.eigvalsh(A)
    np.testing.assert_allclose(float(m.condition), np.sqrt(ev[-1] / ev[0]), rtol=1e-10)


def test_pose_and_platform_outputs():
    """A spatial pose task (position and rotation vector) with the platform's heading."""
    base = manipulator("unicycle-6dof")
    mm = MobileManipulator(
        base.platform,
        base.arm,
        base.mount,
        task="pose",
        platform_outputs=("theta",),
        rest_posture=base.rest_posture,
    )
    assert mm.task_names == ("ee_x", "ee_y", "ee_z", "ee_rx", "ee_ry", "ee_rz", "theta")
    basis = mm.basis(FourierBasis((1, 1)))
    lam_goal = mm.initial_configuration(basis) + 0.1
    q0 = np.zeros(3)
    goal = np.asarray(
        kinematics.endpoint(mm.problem(q0, np.zeros(7), basis), jnp.asarray(lam_goal))
    )
    problem = mm.problem(q0, goal, basis)
    sol = ek.solve(
        problem, ek.JacobianIK(Pseudoinverse(), gamma=0.5), mm.initial_configuration(basis)
    )
    assert sol.status == ek.Status.CONVERGED
    assert check_solution(mm, basis, q0, sol.lam, goal, 1e-6).holds


# -- files and the command line ------------------------------------------------------------


def test_manipulator_file(tmp_path):
    (tmp_path / "arm.urdf").write_text(urdf_path().read_text())
    (tmp_path / "mm.toml").write_text(
        'platform = "unicycle"\nmount = [0.1, 0.0, 0.3, 0.0]\n'
        "rest_posture = [0.0, -0.6, 1.2, -0.6, 0.3, 0.0]\n"
        '[arm]\ntype = "urdf"\nfile = "arm.urdf"\ntip = "tool0"\n'
        "[metric]\njoint_weights = [1, 1, 1, 2, 2, 2]\n"
    )
    entry = registry.resolve(str(tmp_path / "mm.toml"))
    mm = entry.system.extras["manipulator"]
    assert mm.n_joints == 6 and mm.joint_weights == (1, 1, 1, 2, 2, 2)
    np.testing.assert_allclose(mm.basis().joint_weights[-1], 2.0 * 3.0**2)  # W h², h = 3
    (tmp_path / "dh.toml").write_text(
        'platform = "car"\n[arm]\ntype = "dh"\nrows = [[0.5, 0, 0, 0], [0.4, 0, 0, 0]]\n'
    )
    mm = registry.resolve(str(tmp_path / "dh.toml")).system.extras["manipulator"]
    assert mm.arm.planar and mm.task_names == ("ee_x", "ee_y")
    (tmp_path / "bad.toml").write_text('platform = "unicycle"\n[arm]\ntype = "planar"\n')
    with pytest.raises(InputError, match="bad.toml: arm: lengths"):
        registry.resolve(str(tmp_path / "bad.toml"))
    (tmp_path / "bad2.toml").write_text('platform = "unicycle"\nwheels = 3\n[arm]\n')
    with pytest.raises(InputError, match="bad2.toml"):
        registry.resolve(str(tmp_path / "bad2.toml"))


def test_cli_solves_a_manipulator(capsys):
    code, out, _ = run_cli(
        ["solve", "--system", "unicycle-3link", "--target", "1.5,1.0", "--json"], capsys
    )
    report = json.loads(out)
    assert code == 0 and report["status"] == "converged" and report["check"]["holds"]
    mm = report["manipulator"]
    assert len(mm["joints"]) == 3 and len(mm["end_effector"]) == 2
    np.testing.assert_allclose(mm["end_effector"], [1.5, 1.0], atol=1e-6)
    q = np.asarray(report["trajectory"]["q"])
    np.testing.assert_allclose(q[0, 3:], manipulator("unicycle-3link").posture)
    np.testing.assert_allclose(q[-1, 3:], mm["joints"])
    code, _, err = run_cli(["solve", "--system", "unicycle-3link", "--target", "1,2,3"], capsys)
    assert code == 2 and err.count("\n") == 1 and "--target" in err


def test_cli_draws_the_arm(tmp_path, capsys):
    png = tmp_path / "mm.png"
    code, _, _ = run_cli(
        ["solve", "--system", "car-2link", "--target", "1.0,1.5", "--plot", str(png)], capsys
    )
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_arm_integrator_equals_the_whole_system_integrated(three_link):
    """The platform alone plus the joints in closed form = RK4 on the whole system."""
    from endoik.model.integrators import RK4

    _, basis, problem, lam = three_link
    whole = problem.replace(integrator=RK4(problem.integrator.steps))
    lam = jnp.asarray(lam) + 0.1
    a = kinematics.endpoint_and_jacobian(problem, lam)
    b = kinematics.endpoint_and_jacobian(whole, lam)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-13)
    for x, y in zip(
        kinematics.trajectory(problem, lam), kinematics.trajectory(whole, lam), strict=True
    ):
        np.testing.assert_allclose(x, y, atol=1e-13)


def test_rest_to_rest_platform():
    """A rest-to-rest basis of the platform (a full metric block): the platform starts and
    stops at rest, and the solution holds in fact."""
    from endoik.model.bases import RestBasis

    mm = manipulator("unicycle-3link")
    basis = mm.basis(RestBasis(FourierBasis((2, 2))))
    assert not basis.metric_is_diagonal
    q0 = np.zeros(3)
    problem = mm.problem(q0, [1.2, 0.9], basis)
    lam0 = np.concatenate([0.3 * np.ones(basis.platform_size), mm.joint_coordinates(mm.posture)])
    sol = ek.solve(problem, ek.JacobianIK(Pseudoinverse(), gamma=0.5), lam0)
    assert sol.status == ek.Status.CONVERGED
    u = np.asarray(basis.controls(sol.lam, np.array([0.0, basis.T])))[:, :2]
    np.testing.assert_allclose(u, 0.0, atol=1e-12)
    assert check_solution(mm, basis, q0, sol.lam, [1.2, 0.9], 1e-6).holds


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("task", ["position", "pose"])
@settings(max_examples=5)
@given(st.lists(st.floats(-0.5, 0.5), min_size=16, max_size=16))
def test_every_variant_kinematics_and_jacobian(name, task, offsets):
    """For every built-in and task: the tool point equals pinocchio's on the re-integrated
    platform, and the Jacobian equals central differences of the kinematics."""
    from endoik.manipulators.check import arm_tools, platform_endpoint, task_point, world_pose

    mm, basis, q0, endpoints, jacobian = _variant(name, task)
    lam = mm.initial_configuration(basis) + np.asarray(offsets[: basis.size])
    h = 1e-6
    steps = np.concatenate(
        [np.zeros((1, basis.size)), h * np.eye(basis.size), -h * np.eye(basis.size)]
    )
    ys = np.asarray(endpoints(jnp.asarray(lam + steps)))
    qT = platform_endpoint(mm, basis.platform, q0, lam[: basis.platform_size])
    x = mm.joint_positions(lam[basis.joint_slice])
    tool = world_pose(mm, qT) @ arm_tools(mm.arm, [x])[0]
    np.testing.assert_allclose(ys[0], task_point(mm, qT, x, tool), atol=1e-7)
    p = basis.size
    fd = (ys[1 : 1 + p] - ys[1 + p :]).T / (2 * h)
    np.testing.assert_allclose(np.asarray(jacobian(jnp.asarray(lam))), fd, atol=1e-7)


_VARIANTS = {}


def _variant(name, task):
    """The built-in with the task ``task``, its basis, start and compiled maps (once each)."""
    if (name, task) not in _VARIANTS:
        base = manipulator(name)
        mm = MobileManipulator(
            base.platform, base.arm, base.mount, task=task, rest_posture=base.rest_posture
        )
        basis = mm.basis()
        q0 = np.zeros(base.platform.n_states)
        problem = mm.problem(q0, np.zeros(len(mm.task_names)), basis)
        endpoints = jax.jit(jax.vmap(lambda v: kinematics.endpoint(problem, v)))
        jacobian = jax.jit(lambda v: kinematics.jacobian(problem, v))
        _VARIANTS[name, task] = (mm, basis, q0, endpoints, jacobian)
    return _VARIANTS[name, task]
