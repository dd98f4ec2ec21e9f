"""Every solver by name, settings keywords, solve_into, trees and pose tasks."""

import numpy as np
import pytest

import jointly

from conftest import max_abs

# Coupling error bounds (degrees) on the Harmony circle for the solvers the
# paper and the README describe; solvers added later are checked for
# convergence and finite output.
COUPLING_DEG = {"pg": 1.0, "cpg": 0.0501, "priority": 1e-6, "qp": 1e-6}


def test_solvers_are_listed_with_their_settings():
    names = jointly.solvers()
    assert names[:4] == ["jik", "pg", "cpg", "priority"] and "qp" in names
    for kind in names + ["global"]:
        d = jointly.settings(kind)
        assert {"task_tolerance", "max_iterations", "max_step"} <= set(d)


@pytest.mark.parametrize("kind", jointly.solvers())
def test_every_solver_on_harmony_tracks_the_circle_and_holds_its_couplings(harmony, kind):
    res = jointly.track(harmony, "circle", solvers=[kind])
    run = res["runs"][kind]
    m = run["metrics"]
    worst = max(m["constraint_errors_deg"].values())
    assert run["q"].shape == (201, harmony.dof) and np.isfinite(run["q"]).all()
    assert m["e3d_mm"] <= 0.02, f"{kind}: E3D {m['e3d_mm']} mm"
    if kind == "jik":
        assert worst >= 1.0, "J-IK ignores the couplings: it must drift"
    elif kind in COUPLING_DEG:
        assert worst <= COUPLING_DEG[kind], f"{kind}: coupling error {worst} deg"
        assert run["converged"].all()
    assert all(np.isfinite(v).all() for v in run["constraint_errors"].values())


@pytest.mark.parametrize("kind", ["cpg", "priority", "qp"])
def test_one_solve_holds_the_couplings(harmony, kind):
    solver = harmony.solver(kind)
    p, _ = harmony.fk(harmony.home)
    r = solver.solve(p + np.array([0.0, 0.05, 0.05]))
    assert r.status == "converged" and r.converged
    assert r.task_error < 1e-5
    tol = np.radians(0.05) if kind == "cpg" else 1e-9
    assert max_abs(r.constraint_errors) < tol
    assert set(r.constraint_errors) == {c["name"] for c in harmony.constraints}
    assert np.abs(harmony.residuals(r.q)).max() < tol
    assert np.linalg.norm(harmony.fk(r.q)[0] - (p + [0.0, 0.05, 0.05])) < 1e-5
    assert r.iterations >= 1 and r.time_us > 0


def test_settings_keywords_map_to_the_rust_settings(harmony):
    p, _ = harmony.fk(harmony.home)
    far = p + np.array([0.0, 0.1, 0.1])
    s = harmony.solver("priority", max_iterations=1)
    assert s.settings["max_iterations"] == 1
    assert s.solve(far).status == "max_iterations"
    s = harmony.solver("cpg", joint_tolerance=1e-4, gain=0.5, pg_mode="exact_gradient")
    assert s.settings["pg_mode"] == "exact_gradient" and s.settings["gain"] == 0.5
    s = harmony.solver("priority", pinv={"kind": "fixed", "damping": 0.01}, limits="clamp")
    assert s.settings["pinv"] == {"kind": "fixed", "damping": 0.01}
    s = harmony.solver("qp", damping=1e-3, qp_max_iter=50)
    assert s.settings["damping"] == 1e-3
    for kind in jointly.solvers():
        # the defaults round-trip through the keywords
        d = jointly.settings(kind)
        try:
            solver = harmony.solver(kind, **d)
        except ValueError:
            continue  # a solver that cannot run on this model (reported as such)
        assert solver.settings == d and solver.name == kind


def test_unknown_and_wrong_settings(harmony):
    with pytest.raises(TypeError, match="'gain'"):
        harmony.solver("priority", gain=1.0)  # a CPG setting
    with pytest.raises(TypeError, match="'bogus', 'other'"):
        harmony.solver("cpg", bogus=1, other=2)
    with pytest.raises(TypeError, match="max_iterations"):
        harmony.solver("priority", max_iterations=1.5)
    with pytest.raises(TypeError, match="respect_limits"):
        harmony.solver("priority", respect_limits=1)
    with pytest.raises(ValueError, match="task_tolerance"):
        harmony.solver("priority", task_tolerance=float("nan"))
    with pytest.raises(ValueError, match="max_iterations"):
        harmony.solver("priority", max_iterations=-1)
    with pytest.raises(ValueError, match="limits"):
        harmony.solver("priority", limits="sometimes")
    with pytest.raises(ValueError, match="unknown solver"):
        harmony.solver("newton")
    with pytest.raises(ValueError, match="solve_batch"):
        harmony.solver("global")


def test_solve_into_writes_in_place_and_equals_solve(harmony):
    s = harmony.solver("priority")
    p, _ = harmony.fk(harmony.home)
    target = p + np.array([0.0, 0.04, 0.03])
    q = harmony.home.copy()
    buffer = q
    status = s.solve_into(q, target)
    assert status == "converged" and q is buffer
    expected = s.solve(target, seed=harmony.home).q
    assert np.array_equal(q, expected)
    assert np.array_equal(s.last.q, q)
    # a strided view is written through to its base
    wide = np.zeros(2 * harmony.dof)
    wide[::2] = harmony.home
    s.solve_into(wide[::2], target)
    assert np.array_equal(wide[::2], expected) and np.all(wide[1::2] == 0.0)


def test_solve_into_allocates_nothing_in_rust(harmony, panda, bimanual):
    counter = getattr(jointly._jointly, "_rust_allocations", None)
    if counter is None:
        pytest.skip("extension built without the count-allocations feature")
    for model in (harmony, panda, bimanual):
        targets = model.random_targets(20, seed=5)
        for kind in ["jik", "pg", "cpg", "priority"]:
            s = model.solver(kind)
            q = model.home.copy()
            s.solve_into(q, targets[0])
            before = counter()
            for t in targets:
                s.solve_into(q, t)
            assert counter() - before == 0, f"{model.name} {kind}"
    # the counter does count: a solve that returns a new Result allocates
    before = counter()
    harmony.solver("priority").solve(harmony.fk(harmony.home)[0])
    assert counter() > before


def test_pose_tasks_take_seven_numbers(panda):
    p, quat = panda.fk(panda.home)
    s = panda.solver("priority")
    r = s.solve(np.concatenate([p + [0.05, 0.0, -0.05], quat]))
    assert r.status == "converged" and r.orientation_error < 1e-5
    with pytest.raises(ValueError, match="orientation"):
        s.solve(p)


def test_trees_take_one_goal_per_link_task(bimanual):
    tasks = bimanual.link_tasks
    assert len(tasks) == 2
    goals = [bimanual.fk(bimanual.home, link=t["link"])[0] + [0.0, 0.0, 0.03]
             for t in bimanual.tasks if t["goal"]]
    s = bimanual.solver("priority")
    by_array = s.solve(np.array(goals))
    by_list = s.solve(goals)
    by_dict = s.solve({tasks[0]: goals[0], tasks[1]: goals[1]})
    assert by_array.status == "converged"
    assert np.array_equal(by_array.q, by_list.q) and np.array_equal(by_array.q, by_dict.q)
    assert set(by_array.tasks) == set(tasks)
    assert max_abs(by_array.constraint_errors) < 1e-9
    with pytest.raises(ValueError, match="2 link task"):
        s.solve(goals[0])
    with pytest.raises(ValueError, match="not a link task"):
        s.solve({"nose": goals[0], tasks[1]: goals[1]})
    with pytest.raises(ValueError, match="no goal"):
        s.solve({tasks[1]: goals[1]})


def test_time_solve_measures_in_rust(harmony):
    s = harmony.solver("priority")
    p, _ = harmony.fk(harmony.home)
    t = s.time_solve(p + [0.0, 0.01, 0.0], repeat=50)
    assert 0.0 < t < 10_000.0
    with pytest.raises(ValueError):
        s.time_solve(p, repeat=0)


@pytest.mark.parametrize("kind", jointly.solvers())
def test_step_moves_q_in_place_towards_the_target(harmony, kind):
    s = harmony.solver(kind)
    p, _ = harmony.fk(harmony.home)
    target = p + np.array([0.0, 0.02, 0.02])
    q = harmony.home.copy()
    errors = []
    for _ in range(15):
        info = s.step(q, target)
        errors.append(info["position_error"])
        assert set(info) == {"position_error", "orientation_error", "constraint_error", "step_norm"}
    assert abs(errors[0] - np.linalg.norm([0.0, 0.02, 0.02])) < 1e-12
    assert errors[-1] < 1e-4 * errors[0]
    assert np.linalg.norm(harmony.fk(q)[0] - target) < 1e-5
