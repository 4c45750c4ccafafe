"""batch and bench with predictors from Python, record for record against the command line;
a predictor that raises; batched prediction."""

from __future__ import annotations

import pytest

import simgrasp
from conftest import read_jsonl, run_cli, without_predictor

analytic = simgrasp.predictors.analytic


def by_analytic(rgb, depth, camera, gripper):
    """A pure-Python predictor: numpy in, numpy out (the analytic baseline's rectangles)."""
    import numpy as np

    return np.asarray(analytic(rgb, depth, camera, gripper), dtype=np.float64).reshape(-1, 5)


@pytest.fixture(scope="module")
def cli_batch(cli, few_scenes, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "cli.jsonl"
    run_cli(cli, "batch", "--scenes", few_scenes, "--trials-per-scene", 3, "--seed", 4,
            "--predictor", "analytic", "--results", out)
    return read_jsonl(out)


def test_the_builtin_analytic_gives_the_command_lines_records(cli_batch, few_scenes, tmp_path):
    results = tmp_path / "b.jsonl"
    report = simgrasp.batch(few_scenes, analytic, trials_per_scene=3, seed=4, results=results)
    key = lambda r: (r["scene"], r["index"])  # noqa: E731
    # Every field the same, the predictor's name and fingerprint and the settings' hash included.
    assert sorted(read_jsonl(results), key=key) == sorted(cli_batch, key=key)
    assert report["overall"]["trials"] == 9


def test_a_python_predictor_gives_the_command_lines_records_one_for_one(cli_batch, few_scenes, tmp_path):
    results = tmp_path / "p.jsonl"
    report = simgrasp.batch(few_scenes, by_analytic, trials_per_scene=3, seed=4, results=results,
                            fingerprint="v1", json=tmp_path / "p.json")
    mine = read_jsonl(results)
    key = lambda r: (r["scene"], r["index"])  # noqa: E731
    assert sorted(map(without_predictor, mine), key=key) == sorted(map(without_predictor, cli_batch), key=key)
    assert {r["predictor"] for r in mine} == {"python:test_runs.by_analytic"}
    assert {r["settings"]["predictor"] for r in mine} == {"python:test_runs.by_analytic:v1"}
    lifted = sum(r["success"] for r in cli_batch)
    assert report["overall"]["successes"] == lifted
    assert (tmp_path / "p.json").is_file()


def test_a_predictor_that_raises_stops_the_run_and_keeps_the_finished_records(few_scenes, tmp_path):
    results = tmp_path / "r.jsonl"
    calls = []

    class Broken(RuntimeError):
        pass

    def flaky(rgb, depth, camera, gripper):
        calls.append(1)
        if len(calls) == 3:
            raise Broken("the network fell over")
        return analytic(rgb, depth, camera, gripper)

    with pytest.raises(Broken, match="fell over") as caught:
        simgrasp.batch(few_scenes, flaky, trials_per_scene=3, seed=4, results=results, jobs=1)
    assert any(entry.name == "flaky" for entry in caught.traceback)
    # One thread: two trials finished before the third call raised; both are kept.
    assert len(read_jsonl(results)) == 2
    # The same predictor resumes the run from them.
    calls.append(1)
    report = simgrasp.batch(few_scenes, flaky, trials_per_scene=3, seed=4, results=results, jobs=1)
    assert report["overall"]["trials"] == 9 and len(read_jsonl(results)) == 9


def test_batched_prediction_gives_the_same_records(cli_batch, few_scenes, tmp_path):
    sizes = []

    def batched(rgbs, depths, cameras, gripper):
        sizes.append(len(rgbs))
        return [analytic(r, d, c, gripper) for r, d, c in zip(rgbs, depths, cameras)]

    results = tmp_path / "batched.jsonl"
    simgrasp.batch(few_scenes, batched, trials_per_scene=3, seed=4, results=results, predict_batch=4, jobs=2)
    key = lambda r: (r["scene"], r["index"])  # noqa: E731
    mine = sorted(map(without_predictor, read_jsonl(results)), key=key)
    assert mine == sorted(map(without_predictor, cli_batch), key=key)
    assert sum(sizes) == 9 and max(sizes) <= 4


def test_bench_with_a_python_predictor_gives_the_command_lines_rounds(cli, objects, tmp_path):
    cli_out = tmp_path / "cli.jsonl"
    run_cli(cli, "bench", "--scenario", "isolated", "--objects", objects, "--rounds", 2, "--seed", 1,
            "--predictor", "analytic", "--results", cli_out)
    results = tmp_path / "py.jsonl"
    report = simgrasp.bench("isolated", objects, by_analytic, rounds=2, seed=1, results=results)
    theirs = read_jsonl(cli_out)
    mine = read_jsonl(results)
    strip = lambda r: {k: v for k, v in r.items() if k not in ("predictor", "settings", "settings_hash")}  # noqa: E731
    assert sorted(map(strip, mine), key=lambda r: r["round"]) == sorted(map(strip, theirs), key=lambda r: r["round"])
    assert {r["settings"]["predictor"] for r in mine} == {"python:test_runs.by_analytic"}
    successes = sum(a["success"] for r in theirs for a in r["attempts"])
    assert report["success"]["k"] == successes
    assert report["success"]["n"] == sum(len(r["attempts"]) for r in theirs)


def test_bad_arguments_are_badinput(few_scenes, tmp_path):
    with pytest.raises(simgrasp.BadInput, match="results"):
        simgrasp.batch(few_scenes, by_analytic)
    with pytest.raises(simgrasp.BadInput, match="perturb"):
        simgrasp.batch(few_scenes, by_analytic, results=tmp_path / "x.jsonl", perturb="wild")
    with pytest.raises(simgrasp.BadInput):
        simgrasp.batch(tmp_path / "no-such-folder", by_analytic, results=tmp_path / "y.jsonl")

    def wrong_shape(rgb, depth, camera, gripper):
        return [(1.0, 2.0, 3.0)]

    with pytest.raises(simgrasp.BadInput, match=r"\(N, 5\)"):
        simgrasp.batch(few_scenes, wrong_shape, trials_per_scene=1, results=tmp_path / "z.jsonl")
