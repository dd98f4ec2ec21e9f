"""The examples in examples/python run and give what they say."""

import importlib.util
import sys

import numpy as np
import pytest

from conftest import REPO


def example(name):
    path = REPO / "examples" / "python" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"example_{name}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_compare_pg_qp(tmp_path, capsys):
    m = example("compare_pg_qp")
    out = tmp_path / "compare.png"
    res = m.main(["--out", str(out)])
    assert "jik" not in res["runs"] and {"pg", "cpg", "priority", "qp"} <= set(res["runs"])
    printed = capsys.readouterr().out
    assert "| CPG-IK |" in printed and "| Priority |" in printed
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in printed
    else:
        assert out.stat().st_size > 10_000


def test_new_robot(tmp_path):
    m = example("new_robot")
    out = m.run(tmp_path)
    assert (tmp_path / "arm.urdf").is_file() and (tmp_path / "arm.toml").is_file()
    model = out["model"]
    assert model.joints == ["shoulder", "elbow", "parallelogram", "wrist"]
    for kind, tol in (("priority", 1e-9), ("cpg", np.radians(0.05))):
        r = out[kind]
        assert r.status == "converged"
        assert max(abs(v) for v in r.constraint_errors.values()) < tol
        q = r.q
        assert abs(q[2] + q[1]) < tol  # parallelogram = -elbow
    Q, status, info = out["batch"]
    assert (status == "converged").mean() > 0.8
    assert info["constraint_error"][status == "converged"].max() < 1e-9


def test_ray_batch_equals_one_solve_batch(tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install ray)")
    import ray

    m = example("ray_batch")
    import jointly

    model = jointly.load("panda")
    targets = model.random_targets(10_000, seed=11)
    # an iteration budget: the answers do not depend on the machine's load
    settings = {"budget_iterations": 2000, "seed": "mid_range"}
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
        manifest = m.run("panda", targets, tmp_path, chunk=2_500, settings=settings)
    finally:
        ray.shutdown()
    assert len(manifest["chunks"]) == 4 and manifest["n"] == 10_000
    Q_ray = m.load_results(manifest, "q")
    status_ray = m.load_results(manifest, "status")
    Q, status, info = model.solve_batch(targets, **settings)
    assert np.array_equal(Q_ray, Q)
    assert np.array_equal(status_ray, status)
    assert manifest["converged"] == int(info["converged"].sum()) > 9_900
    assert (tmp_path / "manifest.json").is_file()


def test_bench_overhead_runs(capsys):
    """The benchmark script runs (small sizes; its numbers are in README)."""
    m = example("bench_overhead")
    m.main(["--rounds", "1", "--number", "20", "--batch", "200"])
    printed = capsys.readouterr().out
    assert printed.count("solve_into") == 4
    assert "x the throughput of the Rust solve_batch inside the same call" in printed


def test_bench_pink_runs(capsys):
    """The side-by-side with Pink runs where Pink is installed (it is optional)."""
    pytest.importorskip("pink", reason="Pink is not installed (pip install pin-pink qpsolvers daqp)")
    m = example("bench_pink")
    med = m.main(["--rounds", "1", "--number", "40"])
    assert set(med) == {"pink", "qp", "priority"} and all(v > 0 for v in med.values())
    assert "Pink / jointly" in capsys.readouterr().out


def test_readme_python_example_runs():
    """The example of README's `## Python` section runs as printed."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```python\n", 1)[1].split("\n```", 1)[0]
    scope = {}
    exec(compile(block, "README.md (## Python)", "exec"), scope)
    assert scope["r"].status == "converged" and scope["Q"].shape == (10_000, scope["model"].dof)
    assert set(scope["runs"]["runs"]) == {"pg", "cpg", "priority", "qp"}
