"""Type stubs of simgrasp's native module (Rust, PyO3). Users call it through ``simgrasp``."""

from os import PathLike
from typing import Any, Callable, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

RectLike = Sequence[float]
Rects = Sequence[RectLike] | npt.NDArray[np.floating[Any]]
Predict = Callable[[npt.NDArray[np.uint8], npt.NDArray[np.float32], dict[str, Any], dict[str, Any]], Rects]

class Error(Exception):
    """A run failed for a reason other than its input (the command line's exit 1)."""

class BadInput(Error):
    """Bad input: a file, field or argument that is not what was expected (the command line's exit 2)."""

class Observation:
    """The RGB-D image a scene's camera sees after it settles."""

    @property
    def rgb(self) -> npt.NDArray[np.uint8]:
        """Colour, (H, W, 3) uint8."""
    @property
    def depth(self) -> npt.NDArray[np.float32]:
        """Depth, (H, W) float32, camera-frame Z in metres; NaN where nothing was measured."""
    @property
    def camera(self) -> dict[str, Any]:
        """fx, fy, cx, cy (pixels), width, height, world_from_camera (4 x 4 numpy array)."""
    @property
    def view(self) -> str:
        """The view it was rendered from."""
    @property
    def seed(self) -> int:
        """The seed it was rendered with."""

class Plan:
    """A rectangle projected to a gripper pose, or the projection's reason for refusing it."""

    @staticmethod
    def from_pose(
        position_m: Sequence[float],
        orientation_xyzw: Sequence[float],
        opening_m: float,
        view: str = "top",
        perturb: str | None = None,
        seed: int = 0,
    ) -> Plan:
        """A plan of a given gripper pose (world frame, quaternion x, y, z, w; opening in metres)."""
    @property
    def pose(self) -> dict[str, Any] | None:
        """position_m, orientation_xyzw, opening_m; None when refused."""
    @property
    def rejection(self) -> dict[str, Any] | None:
        """kind and reason (and the widths behind it) when refused; else None."""
    @property
    def details(self) -> dict[str, Any] | None:
        """The heights and widths behind the pose (the projection's record)."""
    @property
    def rectangle(self) -> tuple[float, float, float, float, float] | None:
        """The rectangle projected; None for a plan made from a pose."""
    @property
    def accepted(self) -> bool:
        """True when it projected to a pose."""

class Scene:
    """A scene file loaded and checked, with its gripper."""

    @property
    def name(self) -> str:
        """The scene's name."""
    @property
    def path(self) -> str:
        """The scene file."""
    @property
    def gripper(self) -> dict[str, Any]:
        """name, urdf, min_opening_m, max_opening_m, finger_length_m, finger_thickness_m, pad_width_m, limits."""
    def render(self, view: str = "top", seed: int = 0, sensor: str | None = None, perturb: str | None = None) -> Observation:
        """Settles the scene and renders it; sensor: "rgb", "depth" or "both"; perturb: "standard"."""
    def project(self, rect: RectLike, obs: Observation) -> Plan:
        """Projects a rectangle with the observation's depth and camera."""
    def trial(self, plan: Plan, seed: int | None = None) -> dict[str, Any]:
        """outcome, success, lift_height_m, slip_m, reason, grip_force_n (and the full record)."""

def load_scene(path: str | PathLike[str], gripper: str | None = None) -> Scene:
    """Loads a scene file with its gripper (None: the scene's; a name in robots/; a URDF file)."""

class Builtin:
    """A built-in predictor ("analytic", "center", "learned") as a callable."""

    def __init__(self, kind: str) -> None: ...
    @property
    def name(self) -> str:
        """Its name in records."""
    @property
    def fingerprint(self) -> str:
        """What identifies its rectangles in results files."""
    def __call__(self, rgb: npt.NDArray[np.uint8], depth: npt.NDArray[np.float32], camera: dict[str, Any], gripper: dict[str, Any]) -> list[tuple[float, float, float, float, float]]:
        """Rectangles best first."""

class MapNetwork:
    """A grasp-map network that runs in Python, fed and read as a TorchScript one is."""

    def __init__(
        self,
        forward: Callable[[npt.NDArray[np.float32]], Any],
        preset: str = "grconvnet",
        modality: str | None = None,
        width_reading: str = "reference",
        peak_distance: int = 20,
        peak_threshold: float = 0.2,
        fingerprint: str = "",
    ) -> None: ...
    @property
    def name(self) -> str:
        """Its name in records."""
    @property
    def fingerprint(self) -> str:
        """Its fingerprint in records' settings."""
    def __call__(self, rgb: npt.NDArray[np.uint8], depth: npt.NDArray[np.float32], camera: dict[str, Any], gripper: dict[str, Any]) -> list[tuple[float, float, float, float, float]]:
        """Rectangles best first."""

class Episode:
    """A scenario's rounds, one attempt per step (behind simgrasp.GraspEnv)."""

    def __init__(self, scenario: str, objects: str | PathLike[str], seed: int = 0, view: str = "top", gripper: str | None = None) -> None: ...
    def reset(self, round: int, seed: int | None = None) -> Observation:
        """Starts a round: its objects placed and settled, and what the camera sees."""
    def step(self, action: RectLike) -> tuple[bool, dict[str, Any], bool, Observation | None]:
        """(success, the attempt's record, whether the round is over, the next observation)."""
    @property
    def ended(self) -> str | None:
        """How the round ended, or None while it goes on."""
    @property
    def objects_on_table(self) -> int:
        """Objects on the table now."""
    @property
    def gripper(self) -> dict[str, Any]:
        """The gripper dict."""
    @property
    def image_size(self) -> tuple[int, int]:
        """The camera image's (width, height)."""

def batch(
    scenes: str | PathLike[str],
    predict: Predict | Builtin | MapNetwork,
    trials_per_scene: int = 5,
    seed: int = 0,
    results: str | PathLike[str] | None = None,
    *,
    fingerprint: str = "",
    predict_batch: int | None = None,
    screen: int = 5,
    perturb: str = "standard",
    view: str = "top",
    gripper: str | None = None,
    json: str | PathLike[str] | None = None,
    markdown: str | PathLike[str] | None = None,
    jobs: int | None = None,
) -> dict[str, Any]:
    """Runs `simgrasp batch` with the predictor; returns the `--json` report."""

def bench(
    scenario: str,
    objects: str | PathLike[str],
    predict: Predict | Builtin | MapNetwork,
    rounds: int | None = None,
    seed: int = 0,
    results: str | PathLike[str] | None = None,
    *,
    fingerprint: str = "",
    predict_batch: int | None = None,
    screen: int = 5,
    view: str = "top",
    gripper: str | None = None,
    json: str | PathLike[str] | None = None,
    jobs: int | None = None,
) -> dict[str, Any]:
    """Runs `simgrasp bench --scenario SCENARIO` with the predictor; returns the `--json` report."""
