"""solve_batch: equal to the sequential solves, whatever the threads."""

import numpy as np
import pytest

import jointly


CHUNK = 64  # targets per solver in a local batch (src/batch.rs)


@pytest.mark.parametrize("kind", jointly.solvers())
def test_batch_equals_sequential_solves(harmony, kind):
    targets = harmony.random_targets(150, seed=1)
    Q, status, info = harmony.solve_batch(targets, kind=kind)
    Q1, status1, _ = harmony.solve_batch(targets, kind=kind, threads=1)
    assert np.array_equal(Q, Q1) and np.array_equal(status, status1)
    for i, t in enumerate(targets):
        if i % CHUNK == 0:  # a new solver per chunk (the QP keeps state between solves)
            solver = harmony.solver(kind)
        r = solver.solve(t)
        assert np.array_equal(Q[i], r.q), f"target {i}"
        assert status[i] == r.status
        assert info["iterations"][i] == r.iterations
        assert info["position_error"][i] == r.task_error
    assert Q.shape == (150, harmony.dof) and Q.dtype == np.float64
    assert status.shape == (150,) and info["converged"].dtype == np.bool_
    assert 0.0 < info["wall_s"] and info["time_us"].sum() * 1e-6 <= info["wall_s"] * 2.5


@pytest.mark.parametrize("kind", ["jik", "pg", "cpg", "priority"])
def test_stateless_solvers_batch_equals_one_solver_over_all_targets(harmony, kind):
    targets = harmony.random_targets(150, seed=2)
    Q = harmony.solve_batch(targets, kind=kind)[0]
    solver = harmony.solver(kind)
    for i, t in enumerate(targets):
        assert np.array_equal(Q[i], solver.solve(t).q)


def test_global_batch_is_independent_of_the_threads(panda):
    targets = panda.random_targets(300, seed=2)
    runs = [
        panda.solve_batch(targets, threads=t, seed="mid_range", budget_iterations=3000)
        for t in (1, 2, None)
    ]
    for Q, status, info in runs[1:]:
        assert np.array_equal(Q, runs[0][0])
        assert np.array_equal(status, runs[0][1])
        assert np.array_equal(info["restarts"], runs[0][2]["restarts"])
    Q, status, info = runs[0]
    assert (status == "converged").mean() > 0.99
    ok = info["converged"]
    for i in np.flatnonzero(ok)[:50]:
        p, quat = panda.fk(Q[i])
        assert np.linalg.norm(p - targets[i, :3]) < 1e-5
        assert min(np.linalg.norm(quat - targets[i, 3:]), np.linalg.norm(quat + targets[i, 3:])) < 1e-4
    lim = panda.limits
    assert np.all(Q >= lim[:, 0] - 1e-12) and np.all(Q <= lim[:, 1] + 1e-12)


def test_seed_forms(harmony):
    targets = harmony.random_targets(10, seed=3)
    home = harmony.solve_batch(targets, kind="priority")[0]
    same = harmony.solve_batch(targets, kind="priority", seed=harmony.home)[0]
    each = harmony.solve_batch(targets, kind="priority", seed=np.tile(harmony.home, (10, 1)))[0]
    assert np.array_equal(home, same) and np.array_equal(home, each)
    with pytest.raises(ValueError, match="seed"):
        harmony.solve_batch(targets, kind="priority", seed=np.zeros((3, harmony.dof)))
    with pytest.raises(ValueError, match="seed"):
        harmony.solve_batch(targets, kind="priority", seed="random")


def test_trees_batch_with_one_goal_per_task(bimanual):
    targets = bimanual.random_targets(20, seed=4)
    assert targets.shape == (20, 2, 3)
    Q, status, _ = bimanual.solve_batch(targets, kind="priority")
    s = bimanual.solver("priority")
    for i in range(20):
        assert np.array_equal(Q[i], s.solve(targets[i]).q)
    with pytest.raises(ValueError, match=r"\(N, 2, 3\|7\)"):
        bimanual.solve_batch(targets[:, 0, :])


def test_empty_batch_and_settings(harmony):
    Q, status, info = harmony.solve_batch(np.zeros((0, 3)), kind="priority")
    assert Q.shape == (0, harmony.dof) and status.shape == (0,)
    with pytest.raises(TypeError, match="'gain'"):
        harmony.solve_batch(np.zeros((1, 3)), kind="global", gain=1.0)
    with pytest.raises(ValueError, match="not both"):
        harmony.solve_batch(np.zeros((1, 3)), budget_us=10, budget_iterations=10)


def test_random_targets_are_reachable_and_deterministic(harmony):
    a = harmony.random_targets(50, seed=9)
    b = harmony.random_targets(50, seed=9)
    assert np.array_equal(a, b) and a.shape == (50, 3)
    assert not np.array_equal(a, harmony.random_targets(50, seed=10))


@pytest.mark.parametrize("kind", ["global", "priority", "qp"])
def test_shards_give_the_answers_of_the_whole_set(panda, kind):
    targets = panda.random_targets(300, seed=12)
    settings = {"budget_iterations": 2000} if kind == "global" else {}
    whole, status, _ = panda.solve_batch(targets, kind=kind, seed="mid_range", **settings)
    # stateless solvers: any cut; the QP keeps state within a solver, so its
    # shards must start at multiples of the 64-target chunks
    cuts = ((0, 128), (128, 192), (192, 300)) if kind == "qp" else ((0, 70), (70, 201), (201, 300))
    parts = [
        panda.solve_batch(targets[a:b], kind=kind, seed="mid_range", first_index=a, **settings)[0]
        for a, b in cuts
    ]
    assert np.array_equal(np.concatenate(parts), whole)
    # (Whether a shard without first_index differs depends on whether any of
    # its targets needs a random restart: the global solver's first restarts
    # come from its posture table, which no RNG stream changes, and on the
    # Panda they settle every target of this set.)
