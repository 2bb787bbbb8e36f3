"""``g(I_t, a_{t-1})``: the end-to-end layer's network (Fig. 3 of the paper), and its weights files.

An AlexNet-style CNN kept small for real-time control: four convolutions with ReLU and max
pooling over the 64x64 RGB-D picture of the gripper camera (colour, and depth as a fourth
channel: with colour alone a target's height in the picture confounds its height and its
distance, the camera looking down past the fingers; measured: 76 % validation accuracy and a
servo that rocked up and down at 4 cm), the previous move (one-hot) joined to the flattened
features, two fully connected layers, 5 outputs ``[go, up, down, left, right]`` (logits;
trained with cross-entropy). ~0.2 M parameters, ~9 M multiply-adds a picture.

A weights file (``.pt``) holds ``{"state_dict", "meta"}``; ``meta`` says the target, the image
size, the moves, and the provenance (the command, the data file's seed, the commit).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

from kejia_bt.errors import KejiaError
from sim.end_to_end.labels import MOVES

WEIGHTS = Path(__file__).resolve().parent / "weights"
CHANNELS = 4  # R, G, B, depth
DEPTH_RANGE_MM = 300.0  # depth channel: mm / this, clipped to [0, 1] (nothing seen: 1)


class EndToEndNet(nn.Module):
    architecture = "kejia"

    def __init__(self, image_size: int = 64, n_moves: int = len(MOVES)) -> None:
        super().__init__()
        self.image_size, self.n_moves = image_size, n_moves
        self.features = nn.Sequential(
            nn.Conv2d(CHANNELS, 24, 5, stride=2, padding=2), nn.ReLU(inplace=True), nn.MaxPool2d(2),  # 16x16
            nn.Conv2d(24, 48, 3, padding=1), nn.ReLU(inplace=True), nn.MaxPool2d(2),  # 8x8
            nn.Conv2d(48, 64, 3, padding=1), nn.ReLU(inplace=True),
            nn.Conv2d(64, 64, 3, padding=1), nn.ReLU(inplace=True), nn.MaxPool2d(2),  # 4x4
        )
        flat = 64 * (image_size // 16) ** 2
        self.head = nn.Sequential(nn.Linear(flat + n_moves, 128), nn.ReLU(inplace=True), nn.Dropout(0.2),
                                  nn.Linear(128, n_moves))

    def forward(self, images: torch.Tensor, prev: torch.Tensor) -> torch.Tensor:
        """``images`` (B, 4, S, S) float in [0, 1] (:func:`to_input`); ``prev`` (B, 5) one-hot; returns logits (B, 5)."""
        x = self.features(images).flatten(1)
        return self.head(torch.cat([x, prev], dim=1))


class LevineNet(nn.Module):
    """The full end-to-end baseline of Table 2: the structure of Levine et al. (2018)'s grasping
    network scaled to a 64x64 picture, trained like ours on the same minute of labelled data (the
    paper: "we simply generated the actions labels ... and used the network structure proposed by
    Levine et al."). Colour only, as theirs (the depth channel is dropped); a 64-filter 6x6
    convolution with stride 2 and pooling, six 5x5 convolutions and pooling, the motor command
    (here the previous move, one-hot) through a fully connected layer tiled over the feature map
    and added to it, six 3x3 convolutions and pooling, three more, two fully connected layers of
    64, 5 outputs; batch normalisation after every convolution. ~1 M parameters, ~0.2 G
    multiply-adds a picture (ours: 0.2 M and 9 M)."""

    architecture = "levine"

    def __init__(self, image_size: int = 64, n_moves: int = len(MOVES)) -> None:
        super().__init__()
        self.image_size, self.n_moves = image_size, n_moves

        def conv(c_in: int, k: int, stride: int = 1) -> list[nn.Module]:
            return [nn.Conv2d(c_in, 64, k, stride=stride, padding=k // 2), nn.BatchNorm2d(64), nn.ReLU(inplace=True)]

        self.stem = nn.Sequential(*conv(3, 6, 2), nn.MaxPool2d(2),  # 64 -> 32 -> 16
                                  *[m for _ in range(6) for m in conv(64, 5)], nn.MaxPool2d(2))  # -> 8
        self.command = nn.Sequential(nn.Linear(n_moves, 64), nn.ReLU(inplace=True))
        self.body = nn.Sequential(*[m for _ in range(6) for m in conv(64, 3)], nn.MaxPool2d(2),  # -> 4
                                  *[m for _ in range(3) for m in conv(64, 3)])
        flat = 64 * (image_size // 16) ** 2
        self.head = nn.Sequential(nn.Linear(flat, 64), nn.ReLU(inplace=True), nn.Linear(64, 64), nn.ReLU(inplace=True),
                                  nn.Linear(64, n_moves))

    def forward(self, images: torch.Tensor, prev: torch.Tensor) -> torch.Tensor:
        x = self.stem(images[:, :3])
        x = x + self.command(prev)[:, :, None, None]  # (the motor command, tiled over the map)
        return self.head(self.body(x).flatten(1))


#: the networks a weights file may hold, by its meta's "architecture"
ARCHITECTURES = {"kejia": EndToEndNet, "levine": LevineNet}


def make(architecture: str = "kejia", image_size: int = 64) -> nn.Module:
    """A fresh network of ``architecture`` (see :data:`ARCHITECTURES`)."""
    if architecture not in ARCHITECTURES:
        raise KejiaError(f"no network architecture {architecture!r} (architectures: {', '.join(ARCHITECTURES)})")
    return ARCHITECTURES[architecture](image_size)


def to_input(images: np.ndarray, depth: np.ndarray) -> torch.Tensor:
    """RGB uint8 (B, S, S, 3) or (S, S, 3) and depth mm (B, S, S) or (S, S) -> float (B, 4, S, S) in [0, 1]."""
    a, d = np.asarray(images), np.asarray(depth, np.float32)
    if a.ndim == 3:
        a, d = a[None], d[None]
    rgb = torch.from_numpy(np.ascontiguousarray(a)).permute(0, 3, 1, 2).float().div_(255.0)
    d = np.where(d <= 0, DEPTH_RANGE_MM, d) / DEPTH_RANGE_MM
    return torch.cat([rgb, torch.from_numpy(np.clip(d, 0.0, 1.0).astype(np.float32))[:, None]], dim=1)


def save(net: nn.Module, path: str | Path, meta: dict) -> None:
    torch.save({"state_dict": net.state_dict(), "meta": {"image_size": net.image_size, "moves": list(MOVES),
                                                         "architecture": getattr(net, "architecture", "kejia"), **meta}},
               str(path))


def load(path: str | Path) -> tuple[EndToEndNet, dict]:
    """A weights file -> (the network in eval mode, its meta); :class:`WeightsError` with one line if unusable."""
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"{path}: no such weights file")
    try:
        blob = torch.load(str(path), map_location="cpu", weights_only=True)
        meta = blob["meta"]
        net = ARCHITECTURES[meta.get("architecture", "kejia")](int(meta.get("image_size", 64)))
        net.load_state_dict(blob["state_dict"])
    except KejiaError:
        raise
    except Exception as exc:  # a corrupt or foreign file: one line
        raise WeightsError(f"{path}: not a weights file of kejia train ({type(exc).__name__}: "
                           f"{str(exc).splitlines()[0][:120] if str(exc) else ''})") from None
    if list(meta.get("moves", [])) != list(MOVES):
        raise WeightsError(f"{path}: its moves are {meta.get('moves')}, not {list(MOVES)}")
    net.eval()
    return net, meta


def shipped(target: str) -> Path:
    """The committed weights of a shipped target."""
    return WEIGHTS / f"{target}.pt"


class WeightsError(KejiaError):
    """A weights file that cannot be used (one located line)."""


class Policy:
    """The trained network as a controller: :meth:`decide` gives the move and the margin
    between the best two moves' probabilities for one picture and the previous move."""

    def __init__(self, net: EndToEndNet, meta: dict | None = None, threads: int | None = 1) -> None:
        self.net = net.eval()
        self.meta = meta or {}
        if threads:
            torch.set_num_threads(threads)
        self._fast = None  # the network traced for inference (measured: 1.4 -> 1.0 ms a picture here)
        try:
            with torch.inference_mode():
                s = net.image_size
                example = (torch.zeros(1, CHANNELS, s, s), torch.zeros(1, net.n_moves))
                self._fast = torch.jit.optimize_for_inference(torch.jit.trace(net, example))
        except Exception:  # (tracing is an optimisation only)
            self._fast = None

    @staticmethod
    def for_target(target: str, path: str | Path | None = None) -> Policy:
        net, meta = load(path or shipped(target))
        return Policy(net, meta)

    @torch.inference_mode()
    def probabilities(self, image: np.ndarray, depth: np.ndarray, prev: int) -> np.ndarray:
        p = torch.zeros(1, self.net.n_moves)
        p[0, int(prev)] = 1.0
        net = self._fast or self.net
        return torch.softmax(net(to_input(image, depth), p), dim=1)[0].numpy()

    def decide(self, image: np.ndarray, depth: np.ndarray, prev: int) -> tuple[int, float, np.ndarray]:
        """The move (index), the margin between the best two probabilities, all probabilities."""
        probs = self.probabilities(image, depth, prev)
        order = np.argsort(probs)[::-1]
        return int(order[0]), float(probs[order[0]] - probs[order[1]]), probs
