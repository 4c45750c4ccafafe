"""The API's surface: every public item is documented, and every native item is in the stubs."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import simgrasp


def test_every_public_item_has_a_docstring():
    missing = []
    for name in simgrasp.__all__:
        item = getattr(simgrasp, name)
        if not (inspect.getdoc(item) or "").strip():
            missing.append(name)
        if inspect.isclass(item):
            for attr, member in vars(item).items():
                if attr.startswith("_") or attr in ("count", "index"):
                    continue
                if not (inspect.getdoc(member) or "").strip():
                    missing.append(f"{name}.{attr}")
    for name in simgrasp.predictors.__all__:
        if not (inspect.getdoc(getattr(simgrasp.predictors, name)) or "").strip():
            missing.append(f"predictors.{name}")
    assert missing == []


def test_the_stubs_name_every_native_item_and_member():
    stub = ast.parse((Path(simgrasp.__file__).parent / "_native.pyi").read_text())
    stubbed = {}
    for node in stub.body:
        if isinstance(node, ast.ClassDef):
            stubbed[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
        elif isinstance(node, ast.FunctionDef):
            stubbed[node.name] = set()
    native = {n for n in dir(simgrasp._native) if not n.startswith("_")}
    assert native == set(stubbed)
    for name in native:
        item = getattr(simgrasp._native, name)
        if inspect.isclass(item) and not issubclass(item, BaseException):
            members = {m for m in vars(item) if not m.startswith("_")}
            assert members == stubbed[name], name


def test_rect_is_a_named_five_tuple():
    r = simgrasp.Rect(x_px=1, y_px=2, angle_rad=0.5, opening_px=40, plate_px=20)
    assert tuple(r) == (1, 2, 0.5, 40, 20) and r.opening_px == 40
