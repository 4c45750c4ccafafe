"""Fixtures: the checkout's scenes, the command-line binary (the same build's), and a small
generated object library."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli() -> Path:
    binary = Path(os.environ.get("SIMGRASP_BIN", ROOT / "target" / "release" / "simgrasp"))
    if not binary.is_file():
        pytest.fail(f"{binary} is missing: build it first (cargo build --release)")
    return binary


def run_cli(cli: Path, *args, check=True) -> subprocess.CompletedProcess:
    """Runs the command line with one libtorch thread, as the tests' own runs."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True, check=check, env=env)


@pytest.fixture(scope="session")
def objects(cli, tmp_path_factory) -> Path:
    """Six generated objects of CI's seed (9000; the test library, seed 1000, is never used)."""
    out = tmp_path_factory.mktemp("objects") / "lib"
    run_cli(cli, "objects", "--count", 6, "--seed", 9000, "--out", out)
    return out


@pytest.fixture(scope="session")
def few_scenes(root, tmp_path_factory) -> Path:
    """Three library scenes (a box, the mug, the ball) in a folder of their own, with the meshes and
    robots they name, so a batch over them is quick."""
    out = tmp_path_factory.mktemp("scenes")
    (out / "scenes").mkdir()
    for name in ["box", "mug", "ball"]:
        (out / "scenes" / f"{name}.ron").write_text((root / "scenes" / f"{name}.ron").read_text())
    (out / "scenes" / "meshes").symlink_to(root / "scenes" / "meshes")
    (out / "robots").symlink_to(root / "robots")
    return out / "scenes"


def read_jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


def without_predictor(record: dict) -> dict:
    """A record with what names the predictor taken out (its name, its fingerprint in the settings
    and the settings' hash, which covers the fingerprint)."""
    r = json.loads(json.dumps(record))
    r.pop("predictor", None)
    r.pop("settings_hash", None)
    if isinstance(r.get("settings"), dict):
        r["settings"].pop("predictor", None)
    return r
