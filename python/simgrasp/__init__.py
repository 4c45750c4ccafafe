"""simgrasp from Python: grasp rectangles judged in physics.

Load a scene, render what its camera sees, project a grasp rectangle to a 7-D gripper pose and
lift in rapier3d; run a whole batch or benchmark scenario with a predictor written in Python
(a PyTorch model included, no export needed); or step a scenario as a Gymnasium environment.

    import simgrasp
    scene = simgrasp.load_scene("scenes/mug.ron")
    obs = scene.render(view="top")
    rect = simgrasp.Rect(x_px=320, y_px=240, angle_rad=0.0, opening_px=80, plate_px=40)
    plan = scene.project(rect, obs)
    result = scene.trial(plan)

A predictor is any callable ``predict(rgb, depth, camera, gripper)`` returning rectangles best
first: a list of ``Rect`` or of ``(x_px, y_px, angle_rad, opening_px, plate_px)`` tuples, or an
(N, 5) array. Physics, rendering and the projection run in Rust with the GIL released.
"""

from __future__ import annotations

import os as _os
from pathlib import Path as _Path
from typing import NamedTuple as _NamedTuple

_TORCH = "2.11.0"

# simgrasp's libtorch is PyTorch's own: importing torch first loads it (libtorch_cpu, libc10),
# so the native module links against the very libraries a user's `import torch` uses, and one
# process holds one PyTorch. The wheel carries no path to where it was built.
try:
    import torch as _torch
except ImportError as _e:  # pragma: no cover - depends on the environment
    raise ImportError(
        f"simgrasp needs PyTorch {_TORCH} in this Python environment (its libtorch is torch's): "
        f"pip install torch=={_TORCH}, or use the environment scripts/setup.sh makes (.deps/python)"
    ) from _e
if not _torch.__version__.startswith(_TORCH):  # pragma: no cover
    raise ImportError(
        f"simgrasp was built against PyTorch {_TORCH}; this environment has {_torch.__version__}"
    )

# The grippers and the default model travel in the package; the native code finds them here.
_os.environ.setdefault("SIMGRASP_HOME", str(_Path(__file__).resolve().parent / "data"))

from . import _native  # noqa: E402
from ._native import BadInput, Error, Observation, Plan, Scene  # noqa: E402

__version__ = _native.__version__


class Rect(_NamedTuple):
    """A 5-D grasp rectangle in the image's pixel frame (x right, y down).

    ``angle_rad`` is the closing direction, counter-clockwise on screen from +x; ``opening_px``
    the distance the plates travel apart; ``plate_px`` the size of each plate.
    """

    x_px: float
    y_px: float
    angle_rad: float
    opening_px: float
    plate_px: float


def load_scene(path: str | _os.PathLike, gripper: str | None = None) -> Scene:
    """Loads a scene file (``scenes/*.ron``) with its gripper.

    ``gripper``: None for the scene file's own, a gripper of robots/ by name
    (``"robotiq_2f_85"``), or a URDF file. Raises ``BadInput`` naming the file, line and field
    when the scene is not valid.
    """
    return _native.load_scene(_os.fspath(path), gripper)


def batch(
    scenes: str | _os.PathLike,
    predict,
    trials_per_scene: int = 5,
    seed: int = 0,
    results: str | _os.PathLike | None = None,
    *,
    fingerprint: str = "",
    predict_batch: int | None = None,
    screen: int = 5,
    perturb: str = "standard",
    view: str = "top",
    gripper: str | None = None,
    json: str | _os.PathLike | None = None,
    markdown: str | _os.PathLike | None = None,
    jobs: int | None = None,
) -> dict:
    """Runs ``simgrasp batch`` over the scene folder ``scenes`` with ``predict``.

    Every trial is appended to ``results`` (JSON Lines) as it finishes; an existing file
    resumes. Returns the report the command line's ``--json`` writes (and writes it to ``json``
    when given). The records are the command line's, so ``simgrasp merge``, ``--baseline`` and
    ``--html`` work on them. The predictor's fingerprint in the records' settings is
    ``python:MODULE.QUALNAME`` plus ``:fingerprint`` when given: give one that changes with the
    weights. ``predict_batch=N``: ``predict`` takes lists (rgbs, depths, cameras, gripper) of up
    to N images gathered from the worker threads and returns a list of rectangle lists.
    ``screen`` (default 5): rectangles the projection may check per attempt. If ``predict``
    raises, the run stops with its exception; finished trials stay in ``results``.
    """
    return _native.batch(
        _os.fspath(scenes),
        predict,
        trials_per_scene,
        seed,
        None if results is None else _os.fspath(results),
        fingerprint=fingerprint,
        predict_batch=predict_batch,
        screen=screen,
        perturb=perturb,
        view=view,
        gripper=gripper,
        json=None if json is None else _os.fspath(json),
        markdown=None if markdown is None else _os.fspath(markdown),
        jobs=jobs,
    )


def bench(
    scenario: str,
    objects: str | _os.PathLike,
    predict,
    rounds: int | None = None,
    seed: int = 0,
    results: str | _os.PathLike | None = None,
    *,
    fingerprint: str = "",
    predict_batch: int | None = None,
    screen: int = 5,
    view: str = "top",
    gripper: str | None = None,
    json: str | _os.PathLike | None = None,
    jobs: int | None = None,
) -> dict:
    """Runs ``simgrasp bench --scenario SCENARIO`` on the object library ``objects``.

    ``scenario``: "isolated", "packed" or "pile"; ``objects``: a folder made by
    ``simgrasp objects``. Rounds are appended to ``results`` as they finish (an existing file
    resumes); returns the report ``bench --json`` writes. ``screen`` (default 5): how many of
    the predictor's rectangles an attempt may look at, as ``--screen``. Predictor arguments as
    ``batch``.
    """
    return _native.bench(
        scenario,
        _os.fspath(objects),
        predict,
        rounds,
        seed,
        None if results is None else _os.fspath(results),
        fingerprint=fingerprint,
        predict_batch=predict_batch,
        screen=screen,
        view=view,
        gripper=gripper,
        json=None if json is None else _os.fspath(json),
        jobs=jobs,
    )


from . import predictors  # noqa: E402


def __getattr__(name):
    # GraspEnv needs gymnasium, an optional dependency: imported on first use.
    if name == "GraspEnv":
        from .env import GraspEnv

        return GraspEnv
    raise AttributeError(f"module 'simgrasp' has no attribute {name!r}")


__all__ = [
    "BadInput",
    "Error",
    "GraspEnv",
    "Observation",
    "Plan",
    "Rect",
    "Scene",
    "batch",
    "bench",
    "load_scene",
    "predictors",
]
