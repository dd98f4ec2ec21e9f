"""FK and Jacobians against finite differences; residuals and projection."""

import numpy as np
import pytest

import jointly


def random_q(model, rng):
    lim = model.limits
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -np.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.pi)
    return rng.uniform(lo, hi)


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def angular_velocity(q_minus, q_plus, h):
    """omega with R(q+) = exp([omega]x 2h) R(q-), from two unit quaternions."""
    conj = q_minus * np.array([1.0, -1.0, -1.0, -1.0])
    rel = quat_mul(q_plus, conj)
    if rel[0] < 0:
        rel = -rel
    return 2.0 * rel[1:] / (2.0 * h)


def fd_jacobian(model, q, link=None, h=1e-6):
    n = model.dof
    J = np.zeros((6, n))
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        p1, r1 = model.fk(q + dq, link)
        p0, r0 = model.fk(q - dq, link)
        J[:3, i] = (p1 - p0) / (2 * h)
        J[3:, i] = angular_velocity(r0, r1, h)
    return J


@pytest.mark.parametrize("name", ["harmony", "panda", "iiwa14", "dobot-magician", "human-arm"])
def test_jacobian_matches_finite_differences(name, rng):
    model = jointly.load(name)
    for _ in range(5):
        q = random_q(model, rng)
        J = model.jacobian(q)
        assert J.shape == (6, model.dof) and J.dtype == np.float64
        err = np.abs(J - fd_jacobian(model, q)).max()
        assert err < 1e-6, f"{name}: |J - J_fd| = {err}"


def test_tree_jacobians_of_every_link_task_match_finite_differences(bimanual, rng):
    links = [t["link"] for t in bimanual.tasks if t["goal"]]
    assert len(links) == 2
    for _ in range(3):
        q = random_q(bimanual, rng)
        for link in links:
            err = np.abs(bimanual.jacobian(q, link) - fd_jacobian(bimanual, q, link)).max()
            assert err < 1e-6
        # the two arms are different branches: each Jacobian has zero columns of the other arm
        left, right = (bimanual.jacobian(q, l) for l in links)
        assert np.any(np.all(left == 0.0, axis=0)) and np.any(np.all(right == 0.0, axis=0))


def test_eliminated_mimic_jacobian_is_over_the_reduced_variables(rng):
    full = jointly.load("robotiq-2f85")
    reduced = jointly.load("robotiq-2f85", mimic="eliminate")
    assert reduced.dof < full.dof
    q = random_q(reduced, rng)
    err = np.abs(reduced.jacobian(q) - fd_jacobian(reduced, q)).max()
    assert err < 1e-6


def test_fk_is_a_unit_quaternion_and_matches_a_known_posture(panda):
    p, quat = panda.fk(np.zeros(panda.dof))
    assert p.shape == (3,) and quat.shape == (4,)
    assert abs(np.linalg.norm(quat) - 1.0) < 1e-12
    # the Panda at zero (modified DH): the hand's TCP 0.088 m forward and
    # d1 + d3 + d5 - d_flange - d_tcp = 0.333 + 0.316 + 0.384 - 0.107 - 0.1034 up
    assert np.allclose(p, [0.088, 0.0, 0.8226], atol=1e-9)


def test_fk_accepts_lists_and_strided_arrays(harmony):
    q = harmony.home
    p_list, _ = harmony.fk(list(q))
    wide = np.zeros(2 * harmony.dof)
    wide[::2] = q
    p_view, _ = harmony.fk(wide[::2])
    assert np.array_equal(p_list, harmony.fk(q)[0]) and np.array_equal(p_view, p_list)


def test_residuals_and_project(harmony, rng):
    home = harmony.home
    assert np.abs(harmony.residuals(home)).max() < 1e-12
    names = [c["name"] for c in harmony.constraints]
    assert len(names) == 2 and harmony.residuals(home).shape == (2,)
    q = random_q(harmony, rng)
    assert np.abs(harmony.residuals(q)).max() > 1e-3
    p = harmony.project(q)
    assert np.abs(harmony.residuals(p)).max() < 1e-10
    dependent = {c["joint"] for c in harmony.constraints}
    for i, j in enumerate(harmony.joints):
        if j not in dependent:
            assert p[i] == q[i], f"projection moved the independent joint {j}"
    assert q is not p  # a new array; the input is left alone


def test_model_attributes(harmony):
    assert harmony.dof == len(harmony.joints) == harmony.home.shape[0] == 8
    assert harmony.limits.shape == (8, 2) and np.all(harmony.limits[:, 0] <= harmony.limits[:, 1])
    assert harmony.velocity_limits.shape == (8,)
    kinds = sorted(c["kind"] for c in harmony.constraints)
    assert kinds == ["mirror", "polynomial"]
    assert all("=" in c["equation"] for c in harmony.constraints)
    assert harmony.link_tasks == ["right_hand"]
    assert "harmony" in repr(harmony)
    # read-only: the arrays handed out are copies
    h = harmony.home
    h[:] = 0.0
    assert np.abs(harmony.home).max() > 0.1
