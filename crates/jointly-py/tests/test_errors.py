"""Hostile inputs give clean Python exceptions, never a Rust panic."""

import numpy as np
import pytest

import jointly

CLEAN = (ValueError, TypeError, MemoryError, OverflowError, jointly.LoadError)


def call(f, *args, **kwargs):
    """Runs f; returns the exception if it is a clean one, fails on anything else."""
    try:
        f(*args, **kwargs)
    except CLEAN as e:
        return e
    except BaseException as e:  # PanicException derives from BaseException
        pytest.fail(f"{type(e).__name__} from {getattr(f, '__name__', f)}: {e}")
    return None


def test_bad_q_shapes_dtypes_and_values(harmony):
    n = harmony.dof
    for f in (harmony.fk, harmony.jacobian, harmony.residuals, harmony.project):
        with pytest.raises(ValueError, match=r"q must have shape \(8,\)"):
            f(np.zeros(n - 1))
        with pytest.raises(ValueError, match=r"q must have shape"):
            f(np.zeros((2, n)))
        with pytest.raises(TypeError, match="q must be a float64 array, got dtype int64"):
            f(np.zeros(n, dtype=np.int64))
        with pytest.raises(TypeError, match="q must be a float64 array"):
            f(np.zeros(n, dtype=np.float32))
        with pytest.raises(TypeError, match="q must be a float64 array or a sequence"):
            f(["a"] * n)
        with pytest.raises(ValueError, match="q has a non-finite value at index 2"):
            q = harmony.home.copy()
            q[2] = np.nan
            f(q)
    with pytest.raises(ValueError, match="link 'nose'"):
        harmony.fk(harmony.home, link="nose")


def test_bad_targets_and_seeds(harmony):
    s = harmony.solver("priority")
    p, _ = harmony.fk(harmony.home)
    with pytest.raises(ValueError, match="target has a non-finite value"):
        s.solve(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="got 5"):
        s.solve(np.zeros(5))
    with pytest.raises(ValueError, match="orientation"):
        s.solve(np.array([0.3, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="quaternion"):
        jointly.load("panda").solver("priority").solve(np.zeros(7))
    with pytest.raises(TypeError, match="target must be a float64 array"):
        s.solve(np.zeros(3, dtype=np.int32))
    with pytest.raises(ValueError, match="seed has a non-finite value at index 0"):
        s.solve(p, seed=np.full(harmony.dof, np.inf))
    with pytest.raises(ValueError, match=r"seed must have shape \(8,\)"):
        s.solve(p, seed=np.zeros(3))


def test_solve_into_rejects_what_it_cannot_write(harmony):
    s = harmony.solver("priority")
    p, _ = harmony.fk(harmony.home)
    with pytest.raises(TypeError, match="q must be a float64 numpy array"):
        s.solve_into(list(harmony.home), p)
    with pytest.raises(TypeError, match="q must be a float64 numpy array"):
        s.solve_into(harmony.home.astype(np.float32), p)
    ro = harmony.home.copy()
    ro.setflags(write=False)
    with pytest.raises(ValueError, match="q"):
        s.solve_into(ro, p)
    with pytest.raises(ValueError, match=r"q must have shape \(8,\)"):
        s.solve_into(np.zeros(4), p)
    q = harmony.home.copy()
    q[0] = np.nan
    with pytest.raises(ValueError, match="q has a non-finite value"):
        s.solve_into(q, p)


def test_bad_batches(harmony):
    with pytest.raises(ValueError, match=r"targets must have shape \(N, 3\) or \(N, 7\)"):
        harmony.solve_batch(np.zeros(3))
    with pytest.raises(ValueError, match=r"targets\[1\] has a non-finite value"):
        harmony.solve_batch(np.array([[0.3, 0.0, 0.5], [np.nan, 0.0, 0.0]]))
    with pytest.raises(TypeError, match="targets must be a float64 array"):
        harmony.solve_batch(np.zeros((2, 3), dtype=np.int64))
    for threads in (0, -1, 10**6):
        with pytest.raises(ValueError, match="threads"):
            harmony.solve_batch(np.zeros((1, 3)), threads=threads)
    with pytest.raises(TypeError, match="threads"):
        harmony.solve_batch(np.zeros((1, 3)), threads=True)
    # zero-size arrays may claim any extent: nothing is allocated from the shape
    for huge in (np.zeros((0, 10**18)), np.zeros((1, 10**18, 0)), np.zeros((10**18, 0))):
        call(harmony.solve_batch, huge)
        call(harmony.fk, huge)
        call(harmony.solver("pg").solve, huge)
        call(jointly.track, harmony, huge, solvers=["pg"])
    with pytest.raises(ValueError, match=r"got shape \(0, 1000000000000000000\)"):
        harmony.solve_batch(np.zeros((0, 10**18)))
    with pytest.raises(ValueError, match="link task"):
        harmony.solve_batch(np.zeros((0, 2, 3)))
    with pytest.raises(ValueError, match="n is -1"):
        harmony.random_targets(-1)
    with pytest.raises(MemoryError):
        harmony.random_targets(10**18)


def test_extreme_but_finite_values_end_with_a_status(harmony, panda):
    for model in (harmony, panda):
        d = 7 if model.link_tasks and model.tasks[0]["kind"] == "pose" else 3
        far = np.full(d, 1e150)
        if d == 7:
            far[3:] = [1e150, -1e150, 1e150, 1e-300]
        for kind in jointly.solvers():
            try:
                s = model.solver(kind, max_iterations=20)
            except ValueError:
                continue
            r = s.solve(far)
            assert r.status != "converged" and np.isfinite(r.q).all()
        q = np.full(model.dof, 1e300)
        for f in (model.fk, model.jacobian, model.residuals):
            call(f, q)


def test_random_hostile_inputs_never_panic(harmony, bimanual, rng):
    values = [np.nan, np.inf, -np.inf, 0.0, 1e308, -1e308, 5e-324, 1.0]
    dtypes = [np.float64, np.float32, np.int64, np.bool_, np.complex128, object]
    models = [harmony, bimanual]
    solvers = {id(m): [m.solver(k) for k in ("pg", "priority")] for m in models}
    for trial in range(400):
        m = models[trial % 2]
        shape = tuple(int(x) for x in rng.integers(0, 10, size=rng.integers(0, 4)))
        dtype = dtypes[rng.integers(len(dtypes))]
        with np.errstate(all="ignore"):
            try:
                a = rng.choice(values, size=shape).astype(dtype)
            except (TypeError, ValueError):
                a = np.zeros(shape, dtype=dtype)
        for s in solvers[id(m)]:
            call(s.solve, a)
            call(s.solve, m.random_targets(1, seed=trial)[0], seed=a)
            call(s.solve_into, a, m.random_targets(1, seed=trial)[0])
        call(m.fk, a)
        call(m.jacobian, a)
        call(m.project, a)
        call(m.solve_batch, a, kind="priority")
        call(jointly.track, m, a, solvers=["pg"])
    for bad in ([], [[]], {}, {"x": 1}, None, "abc", 3, [1, [2]], [[1, 2, 3], [4]]):
        for s in solvers[id(bimanual)] + solvers[id(harmony)]:
            call(s.solve, bad)
        call(harmony.solve_batch, bad)
        call(jointly.load, bad)
