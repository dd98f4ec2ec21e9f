"""The package: typing stubs that match the extension, docstrings, py.typed."""

import ast
import inspect
from pathlib import Path

import jointly
from jointly import _jointly

PACKAGE = Path(jointly.__file__).parent


def stub_tree():
    return ast.parse((PACKAGE / "_jointly.pyi").read_text())


def test_the_wheel_ships_stubs_and_py_typed():
    assert (PACKAGE / "_jointly.pyi").is_file()
    assert (PACKAGE / "py.typed").is_file()


def test_every_public_name_has_a_stub_and_the_reverse():
    tree = stub_tree()
    stubbed = set()
    classes = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            stubbed.add(node.name)
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef)
            } | {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
        if isinstance(node, ast.AnnAssign):
            stubbed.add(node.target.id)
    runtime = {n for n in dir(_jointly) if not n.startswith("_")} | {"__version__"}
    assert runtime - stubbed == set(), "names without a stub"
    for cls in ("Model", "Solver", "Result"):
        members = {n for n in dir(getattr(_jointly, cls)) if not n.startswith("_")}
        assert members == classes[cls], f"{cls}: stub and extension differ"
    assert set(jointly.__all__) <= runtime | {"__version__"}


def test_everything_public_has_a_docstring():
    for name in ("load", "solvers", "settings", "shipped", "track"):
        assert inspect.getdoc(getattr(jointly, name)), name
    for cls in (jointly.Model, jointly.Solver, jointly.Result, jointly.LoadError):
        assert inspect.getdoc(cls), cls
        for n, member in vars(cls).items():
            if not n.startswith("_"):
                assert inspect.getdoc(member), f"{cls.__name__}.{n}"


def test_signatures_are_visible_to_python():
    sig = inspect.signature(jointly.load)
    assert list(sig.parameters) == ["spec", "base", "tip", "mimic", "task"]
    sig = inspect.signature(jointly.Model.solve_batch)
    assert list(sig.parameters)[:5] == ["self", "targets", "kind", "threads", "seed"]


def test_stubs_agree_with_the_extension_by_mypy_stubtest():
    import subprocess
    import sys

    import pytest

    pytest.importorskip("mypy", reason="mypy is not installed (pip install mypy)")
    allowlist = Path(__file__).with_name("stubtest-allowlist.txt")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "jointly._jointly",
         "--allowlist", str(allowlist), "--ignore-unused-allowlist"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stdout + out.stderr
