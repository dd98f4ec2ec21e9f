"""Typing stubs of the extension module ``jointly._jointly`` (re-exported by ``jointly``)."""

import os
from typing import Any, Literal, Mapping, Sequence, TypedDict, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "LoadError",
    "Model",
    "Result",
    "STATUS_NAMES",
    "Solver",
    "__version__",
    "load",
    "settings",
    "shipped",
    "solvers",
    "track",
]

#: Every status name, in a fixed order: ``converged``, ``max_iterations``,
#: ``unreachable``, ``infeasible``, ``deadline``, ``failed``.
STATUS_NAMES: list[str]

_FloatArray = npt.NDArray[np.float64]
#: A float64 array or a sequence of numbers (other ndarray dtypes are a TypeError).
_ArrayLike = Union[_FloatArray, Sequence[float]]
#: One goal: 3 numbers (x, y, z) for a position task, 7 (x, y, z, qw, qx, qy, qz)
#: for a pose task, 4 (qw, qx, qy, qz) for an orientation task.
_Goal = _ArrayLike
#: One goal for a model with one link task; for k link tasks a (k, 3|7) array,
#: a list of k goals (in ``Model.link_tasks`` order) or a dict task name -> goal.
_TargetLike = Union[_Goal, _FloatArray, Sequence[_Goal], Mapping[str, _Goal]]
#: ``None`` (the home posture), ``"home"``, ``"mid_range"``, an (n,) posture
#: for every target or an (N, n) array, one per target.
_SeedLike = Union[None, Literal["home", "mid_range"], _ArrayLike, _FloatArray]
#: The value of a setting keyword (see ``settings``).
_SettingValue = Union[float, int, bool, str, None, dict[str, Any]]

class LoadError(Exception):
    """A model could not be loaded."""

    #: The file (or ``<name> (shipped)``) at fault.
    file: str
    #: 1-based line in ``file``, or None when unknown.
    line: int | None
    #: The joint, link, key or value the error names, or None.
    item: str | None
    #: For an unknown joint or link name: the closest known names (else empty).
    closest: list[str]

class _Constraint(TypedDict):
    name: str
    kind: str
    joint: str
    equation: str

class _Task(TypedDict):
    name: str
    kind: str
    link: str | None
    priority: int
    weight: float
    goal: bool

class _TaskErrors(TypedDict):
    position: float
    orientation: float
    level: int
    converged: bool

class _BatchInfo(TypedDict, total=False):
    converged: npt.NDArray[np.bool_]
    iterations: npt.NDArray[np.int64]
    restarts: npt.NDArray[np.int64]
    position_error: _FloatArray
    orientation_error: _FloatArray
    constraint_error: _FloatArray
    time_us: _FloatArray
    wall_s: float

def load(
    spec: str | os.PathLike[str],
    base: str | None = None,
    tip: str | None = None,
    mimic: Literal["constraint", "eliminate"] | None = None,
    task: Literal["position", "pose", "orientation"] | None = None,
) -> Model:
    """Load a model: a model TOML, a URDF (``tip`` required) or a shipped name.

    ``base``, ``tip``, ``mimic`` and ``task`` override the model file's keys.
    Raises :class:`LoadError` with ``file``, ``line`` and ``item``.
    """

def solvers() -> list[str]:
    """Every built-in solver name (``jik``, ``pg``, ``cpg``, ``priority``, the QP formulations, ...)."""

def settings(kind: str = "priority") -> dict[str, _SettingValue]:
    """The settings keywords of a solver kind (or ``"global"``) with their defaults."""

def _rust_allocations() -> int:
    """Allocations made by Rust code of the extension on this thread (builds with
    the ``count-allocations`` feature only, for the tests)."""

def shipped() -> list[str]:
    """The names of the shipped models."""

def track(
    model: Model,
    trajectory: Literal["circle", "square"] | _FloatArray | None = None,
    solvers: Sequence[str] | str | None = None,
    plane: Literal["frontal", "sagittal", "horizontal"] = "frontal",
    speed: Literal["constant", "variable"] = "constant",
    size: float | None = None,
    points: int = 201,
    duration: float = 10.0,
    seed: int = 42,
    settings: Mapping[str, Mapping[str, _SettingValue]] | None = None,
) -> dict[str, Any]:
    """Track a trajectory with each solver from the home posture.

    ``trajectory``: ``"circle"`` (default) or ``"square"`` starting at the home
    tip position, or an (N, 4) array t,x,y,z ((N, 8) with qw,qx,qy,qz).
    Returns ``{"t", "targets", ["orientations"], "joints", "constraints",
    "runs": {solver: {"label", "q", "reached", "iterations", "status",
    "converged", "constraint_errors", "metrics"}}}``.
    """

@final
class Model:
    """A robot model: chain or tree, joint couplings, tasks, home posture."""

    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of variables (the length of q)."""
    @property
    def joints(self) -> list[str]:
        """The variable joints, in q order."""
    @property
    def links(self) -> list[str]: ...
    @property
    def limits(self) -> _FloatArray:
        """(n, 2) [lower, upper]; +-inf when unlimited."""
    @property
    def velocity_limits(self) -> _FloatArray: ...
    @property
    def home(self) -> _FloatArray:
        """The home posture (a copy), projected onto the couplings."""
    @property
    def constraints(self) -> list[_Constraint]: ...
    @property
    def tasks(self) -> list[_Task]: ...
    @property
    def link_tasks(self) -> list[str]:
        """The link task names, in target order."""
    @property
    def warnings(self) -> list[str]: ...
    def fk(self, q: _ArrayLike, link: str | None = None) -> tuple[_FloatArray, _FloatArray]:
        """(position (3,), quaternion (4,) [w, x, y, z]) of ``link`` (default: the first link task's)."""
    def jacobian(self, q: _ArrayLike, link: str | None = None) -> _FloatArray:
        """(6, n) geometric Jacobian, rows vx vy vz wx wy wz at the link origin, base axes."""
    def residuals(self, q: _ArrayLike) -> _FloatArray:
        """(m,) coupling residuals in ``constraints`` order."""
    def project(self, q: _ArrayLike, tolerance: float = 1e-12) -> _FloatArray:
        """q moved onto the couplings (a new array)."""
    def solver(self, kind: str = "priority", **settings: _SettingValue) -> Solver:
        """A solver by name; unknown keywords are a TypeError naming them."""
    def solve_batch(
        self,
        targets: _FloatArray,
        kind: str = "global",
        threads: int | None = None,
        seed: _SeedLike = None,
        first_index: int = 0,
        **settings: _SettingValue,
    ) -> tuple[_FloatArray, npt.NDArray[np.str_], _BatchInfo]:
        """Solve (N, 3|7) targets ((N, k, 3|7) for k link tasks) on every core, GIL released.

        Returns (Q (N, n), status (N,), info). ``first_index``: the index of
        ``targets[0]`` in a larger set this call is a shard of; shards then give
        exactly the answers of one call over the whole set.
        """
    def random_targets(self, n: int, seed: int = 0) -> _FloatArray:
        """n random reachable targets, (n, 3|7) or (n, k, 3|7)."""

@final
class Solver:
    """An IK solver bound to one model; build once, reuse."""

    @property
    def name(self) -> str: ...
    @property
    def model(self) -> Model: ...
    @property
    def settings(self) -> dict[str, _SettingValue]: ...
    @property
    def last(self) -> Result:
        """The result of the last solve or solve_into."""
    def solve(self, target: _TargetLike, seed: _ArrayLike | None = None) -> Result:
        """Solve from ``seed`` (default: home); the result's q is a new array."""
    def solve_into(self, q: _FloatArray, target: _TargetLike) -> str:
        """Solve from q and write the answer into q in place; returns the status.

        Allocates nothing in Rust after the first call.
        """
    def step(self, q: _FloatArray, target: _TargetLike) -> dict[str, float]:
        """One iteration from q, applied to q in place; the errors before the step
        (``position_error``, ``orientation_error``, ``constraint_error``, ``step_norm``)."""
    def time_solve(self, target: _TargetLike, seed: _ArrayLike | None = None, repeat: int = 1000) -> float:
        """Mean µs of one solve timed inside Rust (to compare with timeit of solve)."""

@final
class Result:
    """The outcome of one solve."""

    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def converged(self) -> bool: ...
    @property
    def q(self) -> _FloatArray: ...
    @property
    def iterations(self) -> int: ...
    @property
    def task_error(self) -> float:
        """Largest position error over the link tasks (m)."""
    @property
    def orientation_error(self) -> float: ...
    @property
    def constraint_errors(self) -> dict[str, float]: ...
    @property
    def tasks(self) -> dict[str, _TaskErrors]: ...
    @property
    def time_us(self) -> float: ...
