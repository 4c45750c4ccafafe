"""GR-ConvNet in PyTorch, judged by simgrasp in physics without exporting it.

The network is the reference's layer layout (Kumra, Joshi, Sahin 2020; skumra/robotic-grasping
``inference/models/grconvnet3.py``, ``GenerativeResnet`` with its ``ResidualBlock``), with its
parameter names, so a state dict trained there loads here and ``simgrasp model import --arch
grconvnet`` reads the same names. Weights come from a file when given (``torch.save`` of a state
dict), else from a seeded Xavier-uniform initialisation, as the reference initialises.

    python examples/python/grconvnet.py --scenes scenes --trials-per-scene 5 --out out/grconvnet-py
        [--weights FILE.pt] [--seed 0] [--torchscript]

judges it with ``simgrasp.batch`` (the Python route: simgrasp crops and normalises the image as
GR-ConvNet's code does, the network runs here, simgrasp reads the maps), writes the records and
the report to ``--out``; ``--torchscript`` also exports it with ``torch.jit.trace`` and runs the
command line's ``batch --model grconvnet.pt --input-preset grconvnet`` on the same trials, and
says whether the two routes gave the same records.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import torch
import torch.nn as nn
import torch.nn.functional as F

import simgrasp


class ResidualBlock(nn.Module):
    """conv-bn-ReLU-conv-bn plus the input (no activation after the sum)."""

    def __init__(self, channels: int, kernel_size: int = 3):
        super().__init__()
        self.conv1 = nn.Conv2d(channels, channels, kernel_size, padding=1)
        self.bn1 = nn.BatchNorm2d(channels)
        self.conv2 = nn.Conv2d(channels, channels, kernel_size, padding=1)
        self.bn2 = nn.BatchNorm2d(channels)

    def forward(self, x_in):
        x = F.relu(self.bn1(self.conv1(x_in)))
        x = self.bn2(self.conv2(x))
        return x + x_in


class GenerativeResnet(nn.Module):
    """GR-ConvNet: four maps (quality, cos 2θ, sin 2θ, width / 150 px) of the input's size."""

    def __init__(self, input_channels: int = 4, channel_size: int = 32, dropout: bool = False, prob: float = 0.0):
        super().__init__()
        c = channel_size
        self.conv1 = nn.Conv2d(input_channels, c, kernel_size=9, stride=1, padding=4)
        self.bn1 = nn.BatchNorm2d(c)
        self.conv2 = nn.Conv2d(c, 2 * c, kernel_size=4, stride=2, padding=1)
        self.bn2 = nn.BatchNorm2d(2 * c)
        self.conv3 = nn.Conv2d(2 * c, 4 * c, kernel_size=4, stride=2, padding=1)
        self.bn3 = nn.BatchNorm2d(4 * c)
        self.res1 = ResidualBlock(4 * c)
        self.res2 = ResidualBlock(4 * c)
        self.res3 = ResidualBlock(4 * c)
        self.res4 = ResidualBlock(4 * c)
        self.res5 = ResidualBlock(4 * c)
        self.conv4 = nn.ConvTranspose2d(4 * c, 2 * c, kernel_size=4, stride=2, padding=1, output_padding=1)
        self.bn4 = nn.BatchNorm2d(2 * c)
        self.conv5 = nn.ConvTranspose2d(2 * c, c, kernel_size=4, stride=2, padding=2, output_padding=1)
        self.bn5 = nn.BatchNorm2d(c)
        self.conv6 = nn.ConvTranspose2d(c, c, kernel_size=9, stride=1, padding=4)
        self.pos_output = nn.Conv2d(c, 1, kernel_size=2)
        self.cos_output = nn.Conv2d(c, 1, kernel_size=2)
        self.sin_output = nn.Conv2d(c, 1, kernel_size=2)
        self.width_output = nn.Conv2d(c, 1, kernel_size=2)
        self.dropout = dropout
        self.dropout_pos = nn.Dropout(p=prob)
        self.dropout_cos = nn.Dropout(p=prob)
        self.dropout_sin = nn.Dropout(p=prob)
        self.dropout_wid = nn.Dropout(p=prob)
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.xavier_uniform_(m.weight, gain=1)

    def forward(self, x_in):
        x = F.relu(self.bn1(self.conv1(x_in)))
        x = F.relu(self.bn2(self.conv2(x)))
        x = F.relu(self.bn3(self.conv3(x)))
        x = self.res5(self.res4(self.res3(self.res2(self.res1(x)))))
        x = F.relu(self.bn4(self.conv4(x)))
        x = F.relu(self.bn5(self.conv5(x)))
        x = self.conv6(x)
        if self.dropout:
            return (
                self.pos_output(self.dropout_pos(x)),
                self.cos_output(self.dropout_cos(x)),
                self.sin_output(self.dropout_sin(x)),
                self.width_output(self.dropout_wid(x)),
            )
        return self.pos_output(x), self.cos_output(x), self.sin_output(x), self.width_output(x)


def load(weights: str | os.PathLike | None = None, seed: int = 0) -> GenerativeResnet:
    """The network in evaluation mode: the state dict in ``weights`` (``torch.save``), else the
    seeded initialisation."""
    torch.manual_seed(seed)
    net = GenerativeResnet()
    if weights is not None:
        net.load_state_dict(torch.load(weights, map_location="cpu", weights_only=True))
    return net.eval()


def predictor(
    net: GenerativeResnet, fingerprint: str = "", peak_threshold: float = 0.2
) -> simgrasp.predictors.MapNetwork:
    """The network as a simgrasp predictor: simgrasp feeds it GR-ConvNet's input (the 224 px
    centre crop, depth then RGB, normalised as the reference does) and reads its maps as it reads
    a TorchScript GR-ConvNet's, peaks above `peak_threshold`; only the forward pass runs in Python."""

    @torch.no_grad()
    def forward(x):
        return net(torch.from_numpy(x))

    return simgrasp.predictors.MapNetwork(
        forward, preset="grconvnet", peak_threshold=peak_threshold, fingerprint=fingerprint
    )


def export(net: GenerativeResnet, path: str | os.PathLike) -> None:
    """The TorchScript route: traced on GR-ConvNet's input size, for ``--model FILE.pt
    --input-preset grconvnet``."""
    with torch.no_grad():
        torch.jit.trace(net.eval(), torch.zeros(1, 4, 224, 224)).save(str(path))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", default="scenes")
    p.add_argument("--trials-per-scene", type=int, default=5)
    p.add_argument("--seed", type=int, default=0, help="the batch seed, and the initialisation's")
    p.add_argument("--weights", help="a state dict saved with torch.save (default: the seeded initialisation)")
    p.add_argument("--out", default="out/grconvnet-py")
    p.add_argument("--torchscript", action="store_true", help="also run the TorchScript export through the command line")
    p.add_argument("--simgrasp", default=str(Path(__file__).resolve().parents[2] / "target/release/simgrasp"))
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    net = load(args.weights, args.seed)
    tag = f"weights={args.weights}" if args.weights else f"seeded-init={args.seed}"
    report = simgrasp.batch(args.scenes, predictor(net, tag), trials_per_scene=args.trials_per_scene,
                            seed=args.seed, results=out / "python.jsonl", json=out / "python.json")
    o = report["overall"]
    print(f"Python route: {o['successes']} of {o['trials']} lifted ({out / 'python.jsonl'})")
    if not args.torchscript:
        return 0
    export(net, out / "grconvnet.pt")
    subprocess.run([args.simgrasp, "batch", "--scenes", args.scenes, "--trials-per-scene", str(args.trials_per_scene),
                    "--seed", str(args.seed), "--model", str(out / "grconvnet.pt"), "--input-preset", "grconvnet",
                    "--results", str(out / "torchscript.jsonl"), "--json", str(out / "torchscript.json")],
                   check=True, stdout=subprocess.DEVNULL)
    same = same_records(out / "python.jsonl", out / "torchscript.jsonl")
    print(f"TorchScript route: {'the same records' if same else 'DIFFERENT records'} ({out / 'torchscript.jsonl'})")
    return 0 if same else 1


def same_records(a, b) -> bool:
    """Whether two results files hold the same trials with the same outcomes, every field but the
    predictor's name and fingerprint."""

    def load_records(path):
        rows = [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]
        for r in rows:
            r.pop("predictor", None)
            r.pop("settings_hash", None)
            r.get("settings", {}).pop("predictor", None)
        return sorted(rows, key=lambda r: (r["scene"], r["index"]))

    return load_records(a) == load_records(b)


if __name__ == "__main__":
    sys.exit(main())
