"""jointly.track: generated and user trajectories, with the paper's metrics."""

import numpy as np
import pytest

import jointly


def test_circle_with_every_keyword(harmony):
    res = jointly.track(harmony, "circle", solvers="pg,priority", plane="sagittal",
                        speed="variable", size=0.1, points=51, duration=5.0, seed=7)
    assert res["t"].shape == (51,) and res["targets"].shape == (51, 3)
    assert res["joints"] == harmony.joints and len(res["constraints"]) == 2
    assert list(res["runs"]) == ["pg", "priority"]
    # sagittal: y constant; a circle of diameter 0.1 m
    assert np.ptp(res["targets"][:, 1]) < 1e-12
    assert abs(np.ptp(res["targets"][:, 0]) - 0.1) < 1e-3
    run = res["runs"]["priority"]
    assert run["label"] == "Priority"
    assert run["status"].shape == (51,) and (run["status"] == "converged").all()
    assert run["metrics"]["points"] == 51 and run["metrics"]["failed_points"] == 0
    assert np.abs(run["reached"] - res["targets"]).max() < 1e-5


def test_an_array_trajectory_gives_the_same_run_as_the_generated_one(harmony):
    gen = jointly.track(harmony, "square", solvers=["cpg"], points=41)
    arr = np.column_stack([gen["t"], gen["targets"]])
    user = jointly.track(harmony, arr, solvers=["cpg"])
    assert np.array_equal(gen["runs"]["cpg"]["q"], user["runs"]["cpg"]["q"])
    assert gen["runs"]["cpg"]["metrics"] == user["runs"]["cpg"]["metrics"]


def test_pose_trajectories(panda):
    p, quat = panda.fk(panda.home)
    t = np.linspace(0.0, 1.0, 21)
    rows = [[ti, p[0], p[1] + 0.05 * np.sin(np.pi * ti), p[2], *quat] for ti in t]
    res = jointly.track(panda, np.array(rows), solvers=["priority"])
    assert res["orientations"].shape == (21, 4)
    assert res["runs"]["priority"]["converged"].all()


def test_settings_per_solver_and_errors(harmony):
    res = jointly.track(harmony, "circle", solvers=["priority"], points=11,
                        settings={"priority": {"max_iterations": 1}})
    assert (res["runs"]["priority"]["iterations"] <= 1).all()
    with pytest.raises(ValueError, match="not one of the solvers"):
        jointly.track(harmony, solvers=["pg"], settings={"cpg": {}})
    with pytest.raises(TypeError, match="'gain'"):
        jointly.track(harmony, solvers=["priority"], settings={"priority": {"gain": 2.0}})
    with pytest.raises(ValueError, match="trajectory"):
        jointly.track(harmony, "triangle")
    with pytest.raises(ValueError, match="plane"):
        jointly.track(harmony, plane="coronal")
    with pytest.raises(ValueError, match="increase strictly"):
        jointly.track(harmony, np.array([[0.0, 0.3, 0.0, 0.5], [0.0, 0.3, 0.0, 0.5]]))
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        jointly.track(harmony, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="points"):
        jointly.track(harmony, points=2)
    with pytest.raises(ValueError, match="unknown solver"):
        jointly.track(harmony, solvers=["newton"])
    # checked by jointly-eval's runner (its ExperimentError becomes a ValueError)
    long = np.zeros((100_001, 4))
    long[:, 0] = np.arange(100_001)
    with pytest.raises(ValueError, match="100001"):
        jointly.track(harmony, long, solvers=["pg"])
    # one trajectory for a two-task tree: the runner asks for one per task
    with pytest.raises(ValueError, match="one per task"):
        jointly.track(jointly.load("harmony-bimanual"), "circle", solvers=["priority"], points=11)
