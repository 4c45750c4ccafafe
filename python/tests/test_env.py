"""simgrasp.GraspEnv: Gymnasium's checker passes, and an episode is a bench round."""

from __future__ import annotations

import numpy as np
import pytest

import simgrasp
from conftest import read_jsonl

gym = pytest.importorskip("gymnasium")
analytic = simgrasp.predictors.analytic


def first_rectangle(rgb, depth, camera, gripper):
    """Analytic's best rectangle alone: the one action a policy would take."""
    rects = analytic(rgb, depth, camera, gripper)
    return rects[:1]


def test_check_env_passes(objects):
    from gymnasium.utils.env_checker import check_env

    env = simgrasp.GraspEnv(scenario="isolated", objects=objects, seed=0)
    check_env(env, skip_render_check=True)


@pytest.mark.parametrize("scenario", ["isolated", "packed"])
def test_an_episode_is_the_bench_round_with_the_same_rectangles(scenario, objects, tmp_path):
    results = tmp_path / "bench.jsonl"
    simgrasp.bench(scenario, objects, first_rectangle, rounds=1, seed=5, results=results)
    (round_record,) = read_jsonl(results)
    env = simgrasp.GraspEnv(scenario=scenario, objects=objects, seed=5)
    obs, info = env.reset()
    assert obs["rgb"].shape == env.observation_space["rgb"].shape
    rewards, records = [], []
    done = False
    while not done:
        gripper = info["gripper"]
        depth = np.where(obs["depth"] > 0, obs["depth"], np.nan).astype(np.float32)
        rect = first_rectangle(obs["rgb"], depth, info["camera"], gripper)
        action = np.asarray(rect[0] if rect else (1.0, 1.0, 0.0, 1.0, 1.0), dtype=np.float64)
        obs, reward, done, truncated, info = env.step(action)
        assert not truncated
        rewards.append(reward)
        records.append(info["attempt"])
    assert records == round_record["attempts"]
    assert rewards == [1.0 if a["success"] else 0.0 for a in round_record["attempts"]]
    assert info["ended"] == round_record["ended"]


def test_reset_with_a_seed_replays_and_round_picks(objects):
    env = simgrasp.GraspEnv(scenario="isolated", objects=objects, seed=0)
    a, _ = env.reset(seed=11)
    b, _ = env.reset(seed=11)
    np.testing.assert_array_equal(a["rgb"], b["rgb"])
    c, info = env.reset(options={"round": 3})
    assert info["round"] == 3
    assert not np.array_equal(a["rgb"], c["rgb"])
    with pytest.raises(simgrasp.BadInput):
        simgrasp.GraspEnv(scenario="heap", objects=objects)
