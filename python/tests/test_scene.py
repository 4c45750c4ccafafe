"""load_scene, render, project and trial, checked against the command line and against figures
derived independently (the camera's height above the table, the gripper's margin)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import simgrasp
from conftest import run_cli


@pytest.fixture(scope="module")
def mug(root):
    return simgrasp.load_scene(root / "scenes" / "mug.ron")


def test_render_gives_arrays_and_the_camera_of_the_scene_file(mug):
    obs = mug.render(view="top", seed=0)
    assert obs.rgb.shape == (480, 640, 3) and obs.rgb.dtype == np.uint8
    assert obs.depth.shape == (480, 640) and obs.depth.dtype == np.float32
    cam = obs.camera
    # scenes/mug.ron: top camera fx = fy = 525, cx 319.5, cy 239.5, eye 1.32 m, looking down.
    assert (cam["fx"], cam["fy"], cam["cx"], cam["cy"]) == (525.0, 525.0, 319.5, 239.5)
    assert (cam["width"], cam["height"]) == (640, 480)
    m = np.asarray(cam["world_from_camera"])
    assert m.shape == (4, 4)
    np.testing.assert_allclose(m[:3, 3], [0.0, 0.0, 1.32], atol=1e-12)
    np.testing.assert_allclose(m[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)  # optical axis down
    # A corner pixel sees the table top (0.72 m): camera Z there is 1.32 - 0.72 = 0.60 m.
    assert abs(float(obs.depth[5, 5]) - 0.60) < 1e-4
    # The arrays are writable numpy arrays of their own.
    assert obs.rgb.flags.writeable and obs.depth.flags.writeable


def test_render_matches_the_command_line_bit_for_bit(mug, root, cli, tmp_path):
    obs = mug.render(view="top")
    run_cli(cli, "render", "--scene", root / "scenes" / "mug.ron", "--out", tmp_path)
    from PIL import Image
    rgb = np.asarray(Image.open(tmp_path / "rgb.png").convert("RGB"))
    np.testing.assert_array_equal(obs.rgb, rgb)


def test_the_gripper_dict_is_the_urdfs_with_the_projections_margin(mug):
    g = mug.gripper
    assert g["name"] == "simgrasp_parallel_gripper"
    # robots/parallel_gripper.urdf opens 0-100 mm; the projection keeps a 20 mm margin.
    assert (g["min_opening_m"], g["max_opening_m"]) == (0.0, 0.1)
    assert g["limits"]["widest_m"] == pytest.approx(g["max_opening_m"] - 0.02, abs=1e-12)
    assert g["limits"]["clearance_per_side_m"] == pytest.approx(0.01, abs=1e-12)
    assert g["limits"]["pad_width_m"] == g["pad_width_m"]


def test_a_rect_a_tuple_and_an_array_project_alike(mug):
    obs = mug.render()
    best = simgrasp.predictors.analytic(obs.rgb, obs.depth, obs.camera, mug.gripper)[0]
    plans = [
        mug.project(simgrasp.Rect(*best), obs),
        mug.project(tuple(best), obs),
        mug.project(np.array(best), obs),
    ]
    assert plans[0].pose == plans[1].pose == plans[2].pose
    assert plans[0].accepted and plans[0].rejection is None


def test_project_and_trial_give_the_command_lines_closed_loop(mug, root, cli, tmp_path):
    obs = mug.render()
    rects = simgrasp.predictors.analytic(obs.rgb, obs.depth, obs.camera, mug.gripper)
    plan = mug.project(rects[0], obs)
    result = mug.trial(plan)
    out = tmp_path / "trial.json"
    run_cli(cli, "trial", "--scene", root / "scenes" / "mug.ron", "--predictor", "analytic", "--screen", "1", "--json", out)
    report = json.loads(out.read_text())
    first = report["attempts"][0]
    assert first["rectangle"] == dict(zip(["x_px", "y_px", "angle_rad", "opening_px", "plate_px"], rects[0]))
    assert list(plan.pose["position_m"]) == first["projection"]["pose"]["position_m"]
    assert list(plan.pose["orientation_xyzw"]) == first["projection"]["pose"]["orientation_xyzw"]
    assert plan.pose["opening_m"] == first["projection"]["pose"]["opening_m"]
    assert result["outcome"] == first["trial"]["outcome"]
    assert result["lift_height_m"] == first["trial"]["lift_height_m"]
    assert result["slip_m"] == first["trial"]["slip_m"]
    assert result["grip_force_n"] == first["trial"]["final_grip_force_n"]
    assert result["success"] is first["trial"]["success"]


def test_a_refused_rectangle_is_a_rejection_not_a_trial(mug):
    obs = mug.render()
    # Centred on the mug, across it, 5 px open: the fingers would land on the mug.
    plan = mug.project(simgrasp.Rect(320, 240, 0.0, 5, 20), obs)
    assert not plan.accepted and plan.pose is None
    assert plan.rejection["kind"] and plan.rejection["reason"]
    result = mug.trial(plan)
    assert result["success"] is False and result["lift_height_m"] is None
    assert result["reason"] == plan.rejection["reason"]


def test_a_plan_from_a_pose_runs_the_reference_grasp(root, cli, tmp_path):
    scene = simgrasp.load_scene(root / "scenes" / "box.ron")
    out = tmp_path / "ref.json"
    text = (root / "scenes" / "box.ron").read_text()
    name = text.split("reference_grasps")[1].split('name: "')[1].split('"')[0]
    run_cli(cli, "trial", "--scene", root / "scenes" / "box.ron", "--reference", name, "--json", out)
    ref = json.loads(out.read_text())
    pose = ref["grasp"]
    plan = simgrasp.Plan.from_pose(pose["position_m"], pose["orientation_xyzw"], pose["opening_m"])
    result = scene.trial(plan)
    assert result["outcome"] == ref["outcome"]
    assert result["lift_height_m"] == ref["lift_height_m"]


def test_a_seed_without_sensor_or_perturbation_is_refused(mug):
    with pytest.raises(simgrasp.BadInput, match="seed"):
        mug.render(seed=3)
    with pytest.raises(simgrasp.BadInput, match="perturb="):
        simgrasp.Plan.from_pose((0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0), 0.05, seed=3)
    noisy = mug.render(seed=3, sensor="depth")
    other = mug.render(seed=4, sensor="depth")
    assert not np.array_equal(noisy.depth, other.depth, equal_nan=True)
    assert np.array_equal(noisy.depth, mug.render(seed=3, sensor="depth").depth, equal_nan=True)


def test_bad_input_is_badinput_with_the_command_lines_message(root, cli, tmp_path):
    bad = tmp_path / "bad.ron"
    text = (root / "scenes" / "box.ron").read_text().replace("friction", "fiction", 1)
    bad.write_text(text)
    with pytest.raises(simgrasp.BadInput) as caught:
        simgrasp.load_scene(bad)
    done = run_cli(cli, "check", bad, check=False)
    assert done.returncode == 2
    assert str(caught.value) in done.stderr
    assert str(bad) in str(caught.value)
    with pytest.raises(simgrasp.BadInput, match="view"):
        simgrasp.load_scene(root / "scenes" / "box.ron").render(view="sideways")
    assert issubclass(simgrasp.BadInput, simgrasp.Error)
