"""``simgrasp.GraspEnv``: a benchmark scenario as a Gymnasium environment.

An episode is one round of the scenario (isolated, packed or pile) on a generated object
library, played as ``simgrasp bench`` plays it: the same placements from the same seeds, the
same attempt, removal and settling. An observation is the RGB-D image, an action a grasp
rectangle, the reward 1 when exactly one object is lifted and held.
"""

from __future__ import annotations

import math
import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _native

# The depth observation's upper bound, metres: farther than any camera the scenarios place sees
# (their far planes are at most 3 m).
DEPTH_LIMIT_M = 10.0


class GraspEnv(gym.Env):
    """Rounds of ``scenario`` on the object library ``objects``.

    Observations are dicts: ``rgb`` (H, W, 3) uint8 and ``depth`` (H, W) float32, camera-frame Z
    in metres, 0 where nothing was measured. Actions are (x_px, y_px, angle_rad, opening_px,
    plate_px). Episodes are rounds 0, 1, 2, ... of the bench seed ``seed``;
    ``reset(seed=S)`` starts again from round 0 of bench seed S, and
    ``reset(options={"round": R})`` plays round R. ``info`` carries the camera, the gripper
    and, after a step, the attempt's record (outcome, reason, lifted objects, ...).
    """

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(self, scenario="pile", objects=None, seed=0, view="top", gripper=None, render_mode=None):
        if objects is None:
            raise _native.BadInput("objects: GraspEnv needs an object library (a folder made by `simgrasp objects`)")
        if render_mode not in (None, "rgb_array"):
            raise _native.BadInput(f"render_mode: `{render_mode}` is not one of None, rgb_array")
        self.render_mode = render_mode
        self._episode = _native.Episode(scenario, os.fspath(objects), seed=seed, view=view, gripper=gripper)
        self._bench_seed = seed
        self._next_round = 0
        self._round = None
        self._obs = None
        width, height = self._episode.image_size
        self.observation_space = spaces.Dict(
            {
                "rgb": spaces.Box(0, 255, (height, width, 3), np.uint8),
                "depth": spaces.Box(0.0, DEPTH_LIMIT_M, (height, width), np.float32),
            }
        )
        self.action_space = spaces.Box(
            low=np.array([0.0, 0.0, -math.pi / 2, 1.0, 1.0]),
            high=np.array([float(width), float(height), math.pi / 2, float(width), float(height)]),
            dtype=np.float64,
        )

    def _observation(self, obs):
        self._obs = obs
        depth = np.nan_to_num(obs.depth, nan=0.0, posinf=0.0, neginf=0.0).astype(np.float32)
        return {"rgb": obs.rgb, "depth": depth}

    def _info(self):
        return {
            "round": self._round,
            "bench_seed": self._bench_seed,
            "objects_on_table": self._episode.objects_on_table,
            "camera": self._obs.camera,
            "gripper": self._episode.gripper,
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._bench_seed = int(seed)
            self._next_round = 0
        round_ = self._next_round
        if options and "round" in options:
            round_ = int(options["round"])
        self._round = round_
        self._next_round = round_ + 1
        obs = self._episode.reset(round_, self._bench_seed)
        return self._observation(obs), self._info()

    def step(self, action):
        rect = tuple(float(v) for v in np.asarray(action, dtype=np.float64).reshape(5))
        success, record, done, obs = self._episode.step(rect)
        observation = self._observation(obs) if obs is not None else self._observation(self._obs)
        info = self._info()
        info["attempt"] = record
        info["ended"] = self._episode.ended
        return observation, 1.0 if success else 0.0, bool(done), False, info

    def render(self):
        if self.render_mode == "rgb_array" and self._obs is not None:
            return self._obs.rgb
        return None
