"""Type stubs of the latent_dmp package (the extension module latent_dmp._latent_dmp)."""

from collections.abc import Callable, Iterator, Sequence
from os import PathLike
from typing import Any, Literal, Optional, Union, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str

_Path = Union[str, "PathLike[str]"]
_Array = NDArray[np.float64]
_Segment = Union[tuple[int, int], str]
# a task value: a number, or a vector for a vector task parameter
_Task = Union[float, Sequence[float], NDArray[np.float64]]
# one task value per demonstration: numbers, vectors, or a 2-D array (one row each)
_TaskValues = Union[Sequence[float], Sequence[Sequence[float]], NDArray[np.float64]]
# obstacles: (x, y, z, r) rows, metres
_Obstacles = Union[Sequence[tuple[float, float, float, float]], Sequence[Sequence[float]], NDArray[np.float64]]

# a user cost: the rollout's arrays ("times", "latent", "joints", "joint_acc", "params",
# "task_points") and "variance" (the GP predictive variance (n,) along the latent
# trajectory, None for models without one) to a cost, or to (cost, task_error)
_Cost = Callable[[dict[str, Any]], Union[float, tuple[float, Optional[float]]]]

class Demonstrations:
    """Demonstrations loaded by a reader: a sequence of float64 arrays (n_steps, n_dims)
    that keeps the body, channel names and durations."""

    def __len__(self) -> int: ...
    @overload
    def __getitem__(self, index: int) -> _Array: ...
    @overload
    def __getitem__(self, index: slice) -> Demonstrations: ...
    def __iter__(self) -> Iterator[_Array]: ...
    def stack(self) -> _Array: ...
    def __array__(self, dtype: Any = None, copy: Optional[bool] = None) -> NDArray[Any]: ...
    @property
    def channel_names(self) -> list[str]: ...
    @property
    def labels(self) -> list[str]: ...
    @property
    def durations(self) -> list[float]: ...
    @property
    def body(self) -> str: ...

class Stepper:
    """Online execution of a model, one control-loop step at a time."""

    def __init__(self, model: Model, **kwargs: Any) -> None: ...

    def step(self, dt: float, measured: Optional[ArrayLike] = None) -> dict[str, Any]: ...
    def set_goal(
        self,
        *,
        goal: Optional[ArrayLike] = None,
        goal_pose: Optional[ArrayLike] = None,
        task: Optional[_Task] = None,
    ) -> None: ...
    def set_tau(self, tau: float) -> None: ...
    def set_task_goal(self, task: _Task) -> dict[str, Any]: ...
    def set_obstacles(self, obstacles: _Obstacles) -> None: ...
    @property
    def clearance(self) -> Optional[float]: ...
    @property
    def task_point(self) -> Optional[_Array]: ...
    @property
    def done(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def phase(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def tau(self) -> float: ...
    @property
    def acceleration_excess(self) -> Optional[float]: ...
    @property
    def positions(self) -> _Array: ...

class TaskMissWarning(UserWarning): ...
class TaskMissError(ValueError): ...
class CouplingMissWarning(TaskMissWarning): ...
class CouplingMissError(TaskMissError): ...

class Model:
    """A fitted latent DMP model."""

    @overload
    def generate(
        self,
        *,
        between: Optional[tuple[int, int]] = None,
        at: Union[float, Sequence[float], NDArray[Any], None] = None,
        z0: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        task: Optional[_Task] = None,
        start_pose: Optional[ArrayLike] = None,
        goal_pose: Optional[ArrayLike] = None,
        hand_height: Optional[float] = None,
        duration: Optional[float] = None,
        tau: float = 1.0,
        n: Optional[int] = None,
        extrapolate: bool = False,
        strict: bool = False,
        return_info: Literal[False] = False,
        base: bool = False,
        obstacles: Optional[_Obstacles] = None,
        scene: Optional[dict[str, Any]] = None,
        point: Optional[str] = None,
        speed_limit: Union[Literal["demonstrated", "off"], float, None] = None,
        acceleration_limit: Union[Literal["demonstrated", "off"], float, None] = None,
    ) -> _Array: ...
    @overload
    def generate(
        self,
        *,
        between: Optional[tuple[int, int]] = None,
        at: Union[float, Sequence[float], NDArray[Any], None] = None,
        z0: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        task: Optional[_Task] = None,
        start_pose: Optional[ArrayLike] = None,
        goal_pose: Optional[ArrayLike] = None,
        hand_height: Optional[float] = None,
        duration: Optional[float] = None,
        tau: float = 1.0,
        n: Optional[int] = None,
        extrapolate: bool = False,
        strict: bool = False,
        return_info: Literal[True],
        base: bool = False,
        obstacles: Optional[_Obstacles] = None,
        scene: Optional[dict[str, Any]] = None,
        point: Optional[str] = None,
        speed_limit: Union[Literal["demonstrated", "off"], float, None] = None,
        acceleration_limit: Union[Literal["demonstrated", "off"], float, None] = None,
    ) -> tuple[_Array, Union[dict[str, Any], list[dict[str, Any]]]]: ...
    def resolve(
        self,
        *,
        between: Optional[tuple[int, int]] = None,
        at: Union[float, Sequence[float], NDArray[Any], None] = None,
        z0: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        task: Optional[_Task] = None,
        start_pose: Optional[ArrayLike] = None,
        goal_pose: Optional[ArrayLike] = None,
        hand_height: Optional[float] = None,
        duration: Optional[float] = None,
        tau: float = 1.0,
        extrapolate: bool = False,
    ) -> dict[str, Any]: ...
    def stepper(
        self,
        *,
        between: Optional[tuple[int, int]] = None,
        at: Union[float, Sequence[float], NDArray[Any], None] = None,
        z0: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        task: Optional[_Task] = None,
        start_pose: Optional[ArrayLike] = None,
        goal_pose: Optional[ArrayLike] = None,
        hand_height: Optional[float] = None,
        duration: Optional[float] = None,
        tau: float = 1.0,
        extrapolate: bool = False,
        phase_stop_gain: float = 0.0,
        lower: Optional[ArrayLike] = None,
        upper: Optional[ArrayLike] = None,
        max_velocity: Optional[ArrayLike] = None,
        goal_switch: Union[Literal["filtered", "keep", "rescale"], float, None] = None,
        obstacles: Optional[_Obstacles] = None,
        scene: Optional[dict[str, Any]] = None,
        point: Optional[str] = None,
        speed_limit: Union[Literal["demonstrated", "off"], float, None] = None,
        acceleration_limit: Union[Literal["demonstrated", "off"], float, None] = None,
    ) -> Stepper: ...
    def project(self, poses: ArrayLike) -> _Array: ...
    @overload
    def map(self, latent: ArrayLike, return_var: Literal[False] = False) -> _Array: ...
    @overload
    def map(
        self, latent: ArrayLike, return_var: Literal[True]
    ) -> tuple[_Array, Optional[_Array]]: ...
    @property
    def latent_points(self) -> _Array: ...
    @property
    def n_demos(self) -> int: ...
    @property
    def latent_dim(self) -> int: ...
    @property
    def channel_names(self) -> list[str]: ...
    @property
    def method(self) -> str: ...
    @property
    def task_values(self) -> list[Optional[Union[float, list[float]]]]: ...
    @property
    def fit_report(self) -> dict[str, Any]: ...
    def evaluate(
        self,
        new_demos: Union[Demonstrations, Sequence[ArrayLike], None] = None,
        task_values: Optional[_TaskValues] = None,
        *,
        fit_iterations: int = 100,
    ) -> dict[str, Any]: ...
    def improve(
        self,
        cost: Union[Literal["via-point", "punch-target"], _Cost],
        *,
        via: Optional[ArrayLike] = None,
        at: Optional[float] = None,
        point: Optional[str] = None,
        target: Optional[ArrayLike] = None,
        margin: Optional[float] = None,
        params: Optional[str] = None,
        variance_weight: Optional[float] = None,
        base: int = 0,
        rollouts_per_update: int = 10,
        updates: int = 30,
        exploration: float = 0.14,
        exploration_scale: Literal["extent", "weight-rms"] = "extent",
        eliteness: float = 10.0,
        decay: float = 0.9,
        seed: int = 0,
        progress: Union[bool, Callable[[int, int, float], object], None] = None,
    ) -> tuple[Model, list[dict[str, Any]]]:
        """PI-BB over the latent DMP with a preset cost or a callable ``cost(rollout)``;
        ``rollout`` holds float64 arrays ``"times"``, ``"latent"``, ``"joints"``,
        ``"joint_acc"``, ``"params"``, ``"task_points"`` (models with a task point) and
        ``"variance"``: the GP predictive variance (n,) along the latent trajectory, or
        ``None`` for models without one (PCA, joint space). ``variance_weight`` (presets
        only, ≥ 0) adds that times the mean variance to the preset's cost."""
        ...
    @property
    def improvement(self) -> Optional[dict[str, Any]]: ...
    def task_points(self, poses: ArrayLike, point: Optional[str] = None) -> _Array: ...
    def save(self, path: _Path) -> None: ...
    def to_json(self) -> str: ...
    @staticmethod
    def from_json(text: str) -> Model: ...
    def write(self, path: _Path, poses: ArrayLike, frame_time: Optional[float] = None) -> None: ...
    def write_amc(self, path: _Path, poses: ArrayLike) -> None: ...
    def write_bvh(
        self, path: _Path, poses: ArrayLike, frame_time: Optional[float] = None
    ) -> None: ...

def fit(
    demos: Union[Demonstrations, Sequence[ArrayLike]],
    *,
    method: str = "ss-gplvm",
    init: str = "lines",
    latent_dim: int = 2,
    iterations: int = 500,
    sigma2: float = 1e-3,
    frames: Optional[int] = None,
    task_values: Optional[_TaskValues] = None,
    seed: int = 0,
    template: str = "line",
    inducing: Optional[int] = None,
    task_function: Optional[Literal["peak-wrist-height", "lwr-final-flange"]] = None,
    sequence_prior: Literal["translation", "task-aligned"] = "translation",
    derivatives: Optional[str] = None,
    basis: Optional[int] = None,
    formulation: Literal["table-i", "hoffmann"] = "table-i",
    register: Literal["none", "extension", "peak-speed"] = "none",
    progress: Union[bool, Callable[[int, int, float], object], None] = None,
) -> Model: ...
def load(path: _Path) -> Model: ...
def read_amc(
    asf: _Path,
    amc: _Path,
    segments: Optional[Sequence[_Segment]] = None,
    every: int = 2,
    frames: Optional[int] = None,
    fps: Optional[float] = None,
    hand: str = "L",
) -> tuple[Demonstrations, list[str]]: ...
def read_bvh(
    path: _Path,
    segments: Optional[Sequence[_Segment]] = None,
    every: int = 2,
    frames: Optional[int] = None,
    hand: str = "L",
) -> tuple[Demonstrations, list[str]]: ...
def read_csv(path: _Path) -> tuple[_Array, Optional[list[str]]]: ...
def read_npy(path: _Path) -> _Array: ...
def _model_from_json(text: str) -> Model: ...
