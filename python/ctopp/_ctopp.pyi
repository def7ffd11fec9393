"""Type stubs of ctopp's extension module (re-exported by the ``ctopp`` package)."""

import os
from typing import Callable, Iterable, Literal, Sequence, final

import numpy as np
import numpy.typing as npt

from typing import TypeAlias

_ArrayLike: TypeAlias = npt.ArrayLike
_FloatArray: TypeAlias = npt.NDArray[np.float64]
_PathLike: TypeAlias = str | os.PathLike[str]
_TorqueSpeed: TypeAlias = dict[str, _ArrayLike]  # {"stall": [...], "no_load_speed": [...]}

__version__: str

class Error(ValueError):
    """Base class of ctopp's errors; the message says where and what to change."""
    field: str  # set for invalid input: the field, e.g. "limits.velocity[2]"

class InfeasibleError(Error):
    """No timing of the path satisfies the limits."""
    s: float | None
    joint: int | None  # 0-based
    limit: str | None  # "torque", "velocity", "acceleration", "boundary speed"
    detail: str | None

class PathError(Error):
    """A tool pose out of reach or a singular configuration."""
    s: float
    point: list[float]  # x, y, z, yaw

class UrdfError(Error):
    """A URDF file or element that cannot be used as given."""
    at: str

class SolverError(Error):
    """The numerical solver stopped without a certified answer either way."""
    solver: str
    status: str

@final
class Robot:
    """A robot model (inverse dynamics τ = ID(q, q̇, q̈)): SCARA, URDF or a Python function."""
    @staticmethod
    def scara(
        *,
        lengths: _ArrayLike | None = None,
        l0: float | None = None,
        masses: _ArrayLike | None = None,
        inertias: _ArrayLike | None = None,
        gravity: float | None = None,
        elbow: float | None = None,
        stroke: _ArrayLike | None = None,
        viscous: _ArrayLike | None = None,
        effort: _ArrayLike | None = None,
    ) -> Robot: ...
    @staticmethod
    def kinematic(dof: int | None = None, joint_names: Sequence[str] | None = None) -> Robot: ...
    @staticmethod
    def urdf(
        file: _PathLike,
        *,
        base_link: str | None = None,
        tip_link: str | None = None,
        gravity: _ArrayLike | None = None,
        ignore_damping: bool = False,
        viscous: _ArrayLike | None = None,
    ) -> Robot: ...
    @staticmethod
    def from_inverse_dynamics(
        function: Callable[[_FloatArray, _FloatArray, _FloatArray], _ArrayLike],
        dof: int,
        *,
        joint_names: Sequence[str] | None = None,
        effort: _ArrayLike | None = None,
        velocity: _ArrayLike | None = None,
        prismatic: Sequence[bool] | None = None,
    ) -> Robot: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def kind(self) -> Literal["scara", "urdf", "kinematic", "callback"]: ...
    @property
    def effort(self) -> list[float | None]: ...
    @property
    def velocity(self) -> list[float | None]: ...
    def inverse_dynamics(self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike) -> _FloatArray: ...

@final
class JointSpline:
    """A C² cubic, C⁴ quintic (spline="quintic") or C¹ Hermite spline in joint space through
    (k, dof) waypoints, s ∈ [0, 1]; a quintic takes ends "natural" or "clamped" only."""
    def __new__(
        cls,
        waypoints: _ArrayLike,
        knots: _ArrayLike | None = None,
        ends: Literal["natural", "clamped", "not-a-knot"] | None = None,
        velocities: _ArrayLike | None = None,
        position_limits: Literal["error", "warn"] | None = None,
        *,
        spline: Literal["cubic", "quintic"] | None = None,
    ) -> JointSpline: ...
    @staticmethod
    def from_csv(
        file: _PathLike,
        *,
        ends: Literal["natural", "clamped", "not-a-knot"] | None = None,
        position_limits: Literal["error", "warn"] | None = None,
        spline: Literal["cubic", "quintic"] | None = None,
    ) -> JointSpline: ...
    @property
    def dof(self) -> int: ...
    @property
    def knots(self) -> _FloatArray: ...
    @property
    def waypoints(self) -> _FloatArray: ...
    @property
    def warnings(self) -> list[str]: ...
    def eval(self, s: float) -> tuple[_FloatArray, _FloatArray, _FloatArray]: ...

@final
class ToolPath:
    """A Cartesian tool path (position + yaw, or a pose on URDF arms), mapped to joints by IK."""
    @staticmethod
    def ellipse(
        center: _ArrayLike,
        u: _ArrayLike,
        v: _ArrayLike,
        yaw: float | None = None,
        *,
        end_yaw: float | None = None,
        rpy: _ArrayLike | None = None,
        end_rpy: _ArrayLike | None = None,
        ik_seed: _ArrayLike | None = None,
        task: Literal["pose", "position_yaw", "position"] | None = None,
        position_limits: Literal["error", "warn"] | None = None,
    ) -> ToolPath: ...
    @staticmethod
    def arc(
        center: _ArrayLike,
        u: _ArrayLike,
        v: _ArrayLike,
        start_angle: float,
        end_angle: float,
        yaw: float | None = None,
        *,
        end_yaw: float | None = None,
        rpy: _ArrayLike | None = None,
        end_rpy: _ArrayLike | None = None,
        ik_seed: _ArrayLike | None = None,
        task: Literal["pose", "position_yaw", "position"] | None = None,
        position_limits: Literal["error", "warn"] | None = None,
    ) -> ToolPath: ...
    @staticmethod
    def line(
        start: _ArrayLike,
        end: _ArrayLike,
        yaw: float | None = None,
        end_yaw: float | None = None,
        *,
        rpy: _ArrayLike | None = None,
        end_rpy: _ArrayLike | None = None,
        ik_seed: _ArrayLike | None = None,
        task: Literal["pose", "position_yaw", "position"] | None = None,
        position_limits: Literal["error", "warn"] | None = None,
    ) -> ToolPath: ...
    @property
    def kind(self) -> Literal["ellipse", "arc", "line"]: ...
    def sample(self, s: float) -> tuple[_FloatArray, _FloatArray, _FloatArray]: ...

@final
class Problem:
    """Robot, path, limits, objective, boundary speeds, grid and solve settings."""
    def __new__(
        cls,
        robot: Robot,
        path: JointSpline | ToolPath,
        *,
        torque: _ArrayLike | None = None,
        torque_min: _ArrayLike | None = None,
        torque_max: _ArrayLike | None = None,
        velocity: _ArrayLike | None = None,
        velocity_min: _ArrayLike | None = None,
        velocity_max: _ArrayLike | None = None,
        acceleration: _ArrayLike | None = None,
        acceleration_min: _ArrayLike | None = None,
        acceleration_max: _ArrayLike | None = None,
        tool_speed: float | None = None,
        tool_angular_speed: float | None = None,
        tool_acceleration: float | None = None,
        torque_speed: _TorqueSpeed | None = None,
        power: _ArrayLike | None = None,
        jerk: _ArrayLike | None = None,
        torque_rate: _ArrayLike | None = None,
        energy: float = 0.0,
        torque_variation: float = 0.0,
        torque_scale: _ArrayLike | None = None,
        start_speed: float = 0.0,
        end_speed: float = 0.0,
        start_acceleration: float | None = None,
        end_acceleration: float | None = None,
        grid_points: int = 1001,
        solver: Literal["auto", "socp", "clarabel", "reachability"] = "auto",
        guarantee: bool = True,
        tolerance: float = 1e-3,
        max_rounds: int | None = None,
        rate_hz: float = 1000.0,
        position_limits: Literal["error", "warn"] | None = None,
    ) -> Problem: ...
    @staticmethod
    def from_toml(file: _PathLike, *, guarantee: bool | None = None) -> Problem: ...
    @staticmethod
    def from_toml_str(
        text: str, base: _PathLike | None = None, *, guarantee: bool | None = None
    ) -> Problem: ...
    def solve(self) -> Solution: ...
    @property
    def dof(self) -> int: ...
    @property
    def grid_points(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def limits(self) -> dict[str, object]: ...
    @property
    def warnings(self) -> list[str]: ...
    def path_eval(self, s: float) -> tuple[_FloatArray, _FloatArray, _FloatArray]: ...

@final
class Solution:
    """The optimal profile of a Problem, its duration, status and the CLI's summary."""
    @property
    def duration(self) -> float: ...
    @property
    def objective(self) -> float: ...
    @property
    def status(self) -> Literal["optimal", "near-optimal"]: ...
    @property
    def solver(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def problem(self) -> Problem: ...
    @property
    def s(self) -> _FloatArray: ...
    @property
    def sd(self) -> _FloatArray: ...
    @property
    def sdd(self) -> _FloatArray: ...
    @property
    def b(self) -> _FloatArray: ...
    @property
    def t(self) -> _FloatArray: ...
    @property
    def summary(self) -> dict[str, object]: ...
    def sample(self, rate_hz: float = 1000.0) -> Trajectory: ...
    def write(self, folder: _PathLike, plots: bool | None = None) -> list[str]: ...

@final
class Trajectory:
    """Samples in time: t, s, sd, sdd (n,), q, qd, qdd, tau, qddd, tau_rate (n, dof)."""
    t: _FloatArray
    s: _FloatArray
    sd: _FloatArray
    sdd: _FloatArray
    q: _FloatArray
    qd: _FloatArray
    qdd: _FloatArray
    tau: _FloatArray
    qddd: _FloatArray
    tau_rate: _FloatArray
    dof: int
    def __new__(
        cls,
        t: _ArrayLike,
        s: _ArrayLike,
        sd: _ArrayLike,
        sdd: _ArrayLike,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        tau: _ArrayLike,
        qddd: _ArrayLike | None = None,
        tau_rate: _ArrayLike | None = None,
    ) -> Trajectory: ...
    @property
    def duration(self) -> float: ...
    def __len__(self) -> int: ...

def solve_many(
    problems: Iterable[Problem],
    workers: int | None = None,
    errors: Literal["raise", "return"] = "raise",
) -> list[Solution | Error]: ...
