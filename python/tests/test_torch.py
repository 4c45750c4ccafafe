"""One process, two PyTorches: the user's `import torch` and simgrasp's libtorch are one library;
the wheel carries no path to the checkout it was built from; and the example's PyTorch GR-ConvNet
gives the same records through the Python route as through its TorchScript export."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import simgrasp
from conftest import read_jsonl, run_cli

torch = pytest.importorskip("torch")


def loaded_libraries(stem: str) -> set[str]:
    return {line.split()[-1] for line in Path("/proc/self/maps").read_text().splitlines() if line.endswith(stem)}


def test_torch_and_simgrasp_share_one_libtorch(root, cli, tmp_path):
    assert torch.__version__.startswith("2.11.0")
    torch_lib = Path(torch.__file__).resolve().parent / "lib"
    for stem in ["libtorch_cpu.so", "libc10.so"]:
        (only,) = loaded_libraries(stem)  # mapped once, from one file
        assert Path(only).resolve().parent == torch_lib
    # The learned default runs in simgrasp's libtorch while torch computes beside it.
    scene = simgrasp.load_scene(root / "scenes" / "mug.ron")
    obs = scene.render()
    before = torch.nn.functional.conv2d(torch.ones(1, 1, 5, 5), torch.ones(1, 1, 3, 3)).sum().item()
    rects = simgrasp.predictors.learned(obs.rgb, obs.depth, obs.camera, scene.gripper)
    after = torch.nn.functional.conv2d(torch.ones(1, 1, 5, 5), torch.ones(1, 1, 3, 3)).sum().item()
    assert before == after == 81.0  # 9 outputs of 9 ones each
    out = tmp_path / "t.json"
    run_cli(cli, "trial", "--scene", root / "scenes" / "mug.ron", "--predictor", "learned", "--screen", "1", "--json", out)
    first = json.loads(out.read_text())["attempts"][0]["rectangle"]
    assert list(rects[0]) == [first[k] for k in ["x_px", "y_px", "angle_rad", "opening_px", "plate_px"]]


def test_the_wheel_carries_no_path_to_where_it_was_built():
    native = Path(simgrasp._native.__file__)
    dynamic = subprocess.run(["readelf", "-d", str(native)], capture_output=True, text=True, check=True).stdout
    assert "RPATH" not in dynamic and "RUNPATH" not in dynamic
    assert "libtorch_cpu.so" in dynamic  # resolved to the one torch loaded
    # The grippers and the default model come from the package.
    data = Path(simgrasp.__file__).resolve().parent / "data"
    import os

    assert Path(os.environ["SIMGRASP_HOME"]).resolve() == data
    assert (data / "robots" / "robotiq_2f_85.urdf").is_file()
    assert (data / "models" / "ggcnn-rgbd-synth" / "checkpoint.safetensors").is_file()


def test_a_gripper_by_name_is_the_packages(root):
    scene = simgrasp.load_scene(root / "scenes" / "box.ron", gripper="robotiq_2f_85")
    data = Path(simgrasp.__file__).resolve().parent / "data"
    assert Path(scene.gripper["urdf"]).resolve() == (data / "robots" / "robotiq_2f_85.urdf").resolve()
    assert scene.gripper["name"] != "simgrasp_parallel_gripper"


@pytest.fixture(scope="module")
def example():
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples" / "python"))
    import grconvnet

    return grconvnet


def seeded(example, tmp_path, set_quality_bias):
    """The example's network at seed 0, its quality bias set by `set_quality_bias` and its width
    bias raised (so the rectangles are wide enough to be tried), saved and loaded again as a
    user's trained weights are."""
    torch.set_num_threads(1)  # as the command line's OMP_NUM_THREADS=1
    net = example.load(seed=0)
    with torch.no_grad():
        set_quality_bias(net.pos_output.bias)
        net.width_output.bias.fill_(0.4)
    weights = tmp_path / "grconvnet.pt"
    torch.save(net.state_dict(), weights)
    return example.load(weights)


def both_routes(example, net, predictor, cli, few_scenes, tmp_path, *flags):
    """The results of a batch over `few_scenes` through `predictor` in Python and through `net`'s
    TorchScript export on the command line with `flags`: the two files, and whether they agree."""
    results = tmp_path / "python.jsonl"
    simgrasp.batch(few_scenes, predictor, trials_per_scene=2, seed=3, results=results, jobs=1)
    module = tmp_path / "grconvnet_ts.pt"
    example.export(net, module)
    run_cli(cli, "batch", "--scenes", few_scenes, "--trials-per-scene", 2, "--seed", 3, "--model", module,
            "--input-preset", "grconvnet", *flags, "--results", tmp_path / "ts.jsonl", "--jobs", 1)
    tried = [r for r in read_jsonl(results) if r.get("rectangle")]
    assert len(tried) >= 3, "the maps gave too few rectangles for the comparison to mean anything"
    return results, example.same_records(results, tmp_path / "ts.jsonl")


def test_the_grconvnet_example_gives_the_same_records_both_routes(example, cli, few_scenes, tmp_path):
    # A seeded network's quality rarely clears the 0.2 peak threshold: raise it, so the maps have
    # peaks and the trials run.
    net = seeded(example, tmp_path, lambda bias: bias.fill_(0.3))
    results, same = both_routes(example, net, example.predictor(net, "test"), cli, few_scenes, tmp_path)
    assert same
    assert {r["predictor"] for r in read_jsonl(results)} == {"python-maps[grconvnet]:grconvnet.predictor.<locals>.forward"}


def test_a_peak_threshold_reads_the_maps_as_the_command_line_does(root, example, cli, few_scenes, tmp_path):
    # The seeded quality, -0.14 to -0.01 on the box, raised by 0.1: some of it above 0, none above
    # the reference's 0.2.
    net = seeded(example, tmp_path, lambda bias: bias.add_(0.1))
    reference, low = example.predictor(net, "test"), example.predictor(net, "test", peak_threshold=0.0)
    assert ":above-" not in reference.fingerprint
    assert ":peaks-20:above-0:test" in low.fingerprint
    # Its quality never clears 0.2, so the reference's threshold proposes nothing; 0 proposes its
    # best places (the order above a threshold is checked in decode.rs's tests).
    scene = simgrasp.load_scene(root / "scenes" / "box.ron")
    obs = scene.render()
    assert reference(obs.rgb, obs.depth, obs.camera, scene.gripper) == []
    assert len(low(obs.rgb, obs.depth, obs.camera, scene.gripper)) > 0
    _, same = both_routes(example, net, low, cli, few_scenes, tmp_path, "--peak-threshold", 0)
    assert same


@pytest.mark.parametrize("threshold", [1.0, -0.1, float("nan")])
def test_a_peak_threshold_outside_zero_to_one_is_refused(threshold):
    with pytest.raises(simgrasp.BadInput, match="peak_threshold"):
        simgrasp.predictors.MapNetwork(lambda x: x, peak_threshold=threshold)
