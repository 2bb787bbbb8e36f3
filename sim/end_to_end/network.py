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


def to_input(images: np.ndarray, depth: np.ndarray) -> torch.Tensor:
    """RGB uint8 (B, S, S, 3) or (S, S, 3) and depth mm (B, S, S) or (S, S) -> float (B, 4, S, S) in [0, 1]."""
    a, d = np.asarray(images), np.asarray(depth, np.float32)
    if a.ndim == 3:
        a, d = a[None], d[None]
    rgb = torch.from_numpy(np.ascontiguousarray(a)).permute(0, 3, 1, 2).float().div_(255.0)
    d = np.where(d <= 0, DEPTH_RANGE_MM, d) / DEPTH_RANGE_MM
    return torch.cat([rgb, torch.from_numpy(np.clip(d, 0.0, 1.0).astype(np.float32))[:, None]], dim=1)


def save(net: EndToEndNet, path: str | Path, meta: dict) -> None:
    torch.save({"state_dict": net.state_dict(), "meta": {"image_size": net.image_size, "moves": list(MOVES), **meta}},
               str(path))


def load(path: str | Path) -> tuple[EndToEndNet, dict]:
    """A weights file -> (the network in eval mode, its meta); :class:`WeightsError` with one line if unusable."""
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"{path}: no such weights file")
    try:
        blob = torch.load(str(path), map_location="cpu", weights_only=True)
        meta = blob["meta"]
        net = EndToEndNet(int(meta.get("image_size", 64)))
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
