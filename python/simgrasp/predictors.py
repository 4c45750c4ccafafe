"""The built-in predictors as callables: ``predict(rgb, depth, camera, gripper)``.

``analytic`` (the depth-geometry baseline), ``center`` (a fixed rectangle at the image centre:
the chance row) and ``learned`` (the committed default network, loaded on first use). Passed to
``simgrasp.batch`` or ``simgrasp.bench`` they run in Rust, exactly as the command line's
``--predictor``; called from Python they return their rectangles as 5-tuples, best first.
"""

from __future__ import annotations

from . import _native
from ._native import MapNetwork

analytic = _native.Builtin("analytic")
center = _native.Builtin("center")

_loaded = {}


def __getattr__(name):
    if name == "learned":
        if name not in _loaded:
            _loaded[name] = _native.Builtin("learned")
        return _loaded[name]
    raise AttributeError(f"module 'simgrasp.predictors' has no attribute {name!r}")


__all__ = ["MapNetwork", "analytic", "center", "learned"]
