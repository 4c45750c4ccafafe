"""What a predictor written in Python costs a batch: the same trials with the same rectangles,
the built-in analytic predictor (Rust, the command line's) against a pure-Python predictor that
returns its rectangles (numpy in, numpy out), and the command line itself, in turn.

    .deps/python/bin/python benches/python_predictor.py [--scenes scenes] [--trials-per-scene 5] [--rounds 3] [--jobs 2]

The target (issue 50): the Python predictor adds at most 10 % to the batch's time. Runs alternate
(this machine's speed wanders by ±20 % within minutes); every run starts from an empty results
file, and the records of the three are checked to be the same trials with the same outcomes.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import simgrasp

analytic = simgrasp.predictors.analytic


def python_predictor(rgb, depth, camera, gripper):
    """numpy in, numpy out: the analytic baseline's rectangles as an (N, 5) array."""
    return np.asarray(analytic(rgb, depth, camera, gripper), dtype=np.float64).reshape(-1, 5)


def outcomes(path):
    rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
    return sorted((r["scene"], r["index"], r["outcome"], r["lift_height_m"]) for r in rows)


def main() -> None:
    root = Path(__file__).resolve().parents[1]
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", default=str(root / "scenes"))
    p.add_argument("--trials-per-scene", type=int, default=5)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--jobs", type=int, default=os.cpu_count())
    p.add_argument("--simgrasp", default=str(root / "target/release/simgrasp"))
    args = p.parse_args()
    times = {"cli": [], "builtin": [], "python": []}
    seen = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for name in times:
                results = Path(tmp) / f"{name}-{k}.jsonl"
                start = time.perf_counter()
                if name == "cli":
                    subprocess.run(
                        [args.simgrasp, "batch", "--scenes", args.scenes, "--trials-per-scene",
                         str(args.trials_per_scene), "--seed", "0", "--predictor", "analytic",
                         "--results", str(results), "--jobs", str(args.jobs)],
                        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                else:
                    predict = analytic if name == "builtin" else python_predictor
                    simgrasp.batch(args.scenes, predict, trials_per_scene=args.trials_per_scene, seed=0,
                                   results=results, jobs=args.jobs)
                times[name].append(time.perf_counter() - start)
                seen.setdefault(name, outcomes(results))
    same = seen["cli"] == seen["builtin"] == seen["python"]
    trials = len(seen["cli"])
    print(f"{trials} trials per run, {args.rounds} rounds in turn, {args.jobs} worker threads")
    for name, ts in times.items():
        print(f"  {name:8s} " + " ".join(f"{t:6.2f}" for t in ts) + f"  s   median {statistics.median(ts):6.2f} s")
    ratio = statistics.median(times["python"]) / statistics.median(times["cli"])
    print(f"python / cli: {ratio:.3f} (target at most 1.10); python / builtin: "
          f"{statistics.median(times['python']) / statistics.median(times['builtin']):.3f}")
    print(f"the three ran the same trials with the same outcomes: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
