"""jointly: inverse kinematics of redundant robots with coupled joints.

Python bindings of the Rust crate ``jointly``. Load a model (a model TOML,
a URDF or a shipped name), then FK, Jacobians, every solver by name and
batches that run on every core with the GIL released::

    import numpy as np
    import jointly

    model = jointly.load("harmony")               # SHR + parallelogram couplings
    solver = model.solver("priority")
    p, quat = model.fk(model.home)
    result = solver.solve(p + [0.0, 0.05, 0.05])
    assert result.status == "converged"
    assert max(abs(v) for v in result.constraint_errors.values()) < 1e-9

Arrays are numpy float64 throughout. Bad shapes, dtypes and NaN are
``ValueError``/``TypeError`` naming the argument; a model that cannot be
loaded is a :class:`LoadError` with ``file``, ``line`` and ``item``.
"""

from ._jointly import (
    STATUS_NAMES,
    LoadError,
    Model,
    Result,
    Solver,
    __version__,
    load,
    settings,
    shipped,
    solvers,
    track,
)

__all__ = [
    "STATUS_NAMES",
    "LoadError",
    "Model",
    "Result",
    "Solver",
    "__version__",
    "load",
    "settings",
    "shipped",
    "solvers",
    "track",
]
