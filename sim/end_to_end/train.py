"""``kejia train DATA.h5``: train (or fine-tune) the end-to-end network on a collected data file.

Cross-entropy over the five moves (each weighted by its rarity), Adam, minibatches of 64; the kitchens (episodes) of the last
``val_fraction`` of the file are held out for validation (pictures of a kitchen look alike: a
random split would flatter the network); the weights of the epoch with the best validation
accuracy are kept. From scratch the learning rate is 1e-3; with ``--pretrained`` (weights
trained on the other targets) the paper's fine-tuning rate 1e-6 is the default. The GPU when
torch sees one, else the CPU. Training stops after ``epochs`` or ``time_limit`` seconds.

A start from scratch can go dead: the picture's features die out in the first epochs and the
network learns the previous move alone (the pen's 3000 pictures from seed 0: validation
accuracy 49.7 % at every epoch, the loss flat at 1.37; from seed 1, 66.3 %). When the
training loss is not 5 % below the loss of the best guess from the previous move alone
(:func:`previous_move_loss`: seed 0's stayed at it, 1.37; seed 1's was 16 % below at epoch 6)
once ``stuck_shown`` pictures have been shown (in steps, not epochs: a small file's epoch is a
few steps), training starts again from the next seed (``restarts`` at most; the last start runs
to the end; the report says how many).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from sim.end_to_end.labels import MOVES, one_hot
from sim.end_to_end.network import EndToEndNet, load, make, to_input

SCRATCH_LR, FINE_TUNE_LR = 1e-3, 1e-6


@dataclass
class TrainConfig:
    epochs: int = 30
    batch: int = 64
    lr: float | None = None  # None: SCRATCH_LR, or FINE_TUNE_LR with pretrained weights
    val_fraction: float = 0.2
    seed: int = 0
    time_limit: float = 110.0  # s of training at most
    pretrained: str | None = None
    architecture: str = "kejia"  # the network (sim.end_to_end.network.ARCHITECTURES; "levine": the baseline)
    device: str | None = None  # None: cuda if available, else cpu
    threads: int = 1  # CPU threads (measured here: 2 threads on the 2 shared cores were slower than 1)
    #: pictures shown (~6 epochs of 2400) by which a start from scratch must have learnt from them
    stuck_shown: int = 15_000
    restarts: int = 2


def split(episodes: np.ndarray, val_fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the training and validation pictures: whole kitchens held out (the last ones)."""
    kitchens = np.unique(episodes)
    n_val = max(1, int(round(len(kitchens) * val_fraction))) if len(kitchens) > 1 and val_fraction > 0 else 0
    held = set(kitchens[len(kitchens) - n_val:].tolist()) if n_val else set()
    mask = np.array([e in held for e in episodes])
    if not n_val:  # one kitchen: a plain split of its pictures
        rng = np.random.default_rng(0)
        mask = rng.random(len(episodes)) < val_fraction
    return np.flatnonzero(~mask), np.flatnonzero(mask)


def accuracy(net: EndToEndNet, images: torch.Tensor, prev: torch.Tensor, labels: torch.Tensor, batch: int = 256) -> float:
    if len(labels) == 0:
        return float("nan")
    net.eval()
    right = 0
    with torch.inference_mode():
        for k in range(0, len(labels), batch):
            right += int((net(images[k:k + batch], prev[k:k + batch]).argmax(1) == labels[k:k + batch]).sum())
    return right / len(labels)


def train(images: np.ndarray, depth: np.ndarray, labels: np.ndarray, prev: np.ndarray, episodes: np.ndarray,
          config: TrainConfig, progress: bool = True) -> tuple[EndToEndNet, dict]:
    """Train on arrays (uint8 RGB (N, S, S, 3), depth mm (N, S, S), moves, previous moves,
    kitchens); returns the network (best validation epoch) and a report."""
    device = torch.device(config.device or ("cuda" if torch.cuda.is_available() else "cpu"))
    if device.type == "cpu":
        torch.set_num_threads(config.threads)
    tr, va = split(episodes, config.val_fraction)
    X, P = to_input(images, depth).to(device), torch.from_numpy(one_hot(prev)).to(device)
    Y = torch.from_numpy(np.asarray(labels, np.int64)).to(device)
    # classes weighted by their rarity ("go" is the rarest, and the one that makes progress)
    counts = np.bincount(np.asarray(labels, np.int64)[tr], minlength=len(MOVES)).astype(np.float64)
    weights = np.where(counts > 0, counts.sum() / np.maximum(counts, 1) / len(MOVES), 0.0)
    loss_fn = nn.CrossEntropyLoss(weight=torch.tensor(weights, dtype=torch.float32, device=device))
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.epochs, desc="train", unit="epoch", file=sys.stderr, dynamic_ncols=True)
    blind = previous_move_loss(prev[tr], labels[tr], weights)
    restarts = 0
    try:
        while True:
            net, lr, best, history, stuck = _attempt(config, config.seed + restarts, X, P, Y, tr, va, loss_fn, device, bar, t0,
                                                     blind=blind if restarts < config.restarts else None)
            if not stuck:
                break
            restarts += 1
            if bar is not None:
                bar.reset()
                bar.set_description(f"train (again, seed {config.seed + restarts}: stuck)")
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    net = net.cpu()
    if best[1] is not None:
        net.load_state_dict(best[1])
    net.eval()
    Xc, Pc, Yc = X.cpu(), P.cpu(), Y.cpu()
    report = {"device": str(device), "seconds": round(seconds, 1), "epochs": len(history), "best_epoch": best[2],
              "seed": config.seed + restarts, "restarts": restarts,
              "lr": lr, "train_images": int(len(tr)), "val_images": int(len(va)),
              "train_accuracy": round(accuracy(net, Xc[tr], Pc[tr], Yc[tr]), 4),
              "val_accuracy": round(best[0], 4), "history": history,
              "val_confusion": confusion(net, Xc[va], Pc[va], Yc[va]) if len(va) else None}
    return net, report


def previous_move_loss(prev, labels, weights) -> float:
    """The (class-weighted) cross-entropy of the best guess from the previous move alone, the
    label's frequencies given each previous move (weighted as the loss weighs them): where a
    network blind to the picture levels off."""
    n = np.zeros((len(MOVES), len(MOVES)))
    np.add.at(n, (np.asarray(prev, np.int64), np.asarray(labels, np.int64)), 1.0)
    wn = n * np.asarray(weights, float)[None, :]
    q = wn / np.maximum(wn.sum(1, keepdims=True), 1e-12)
    return float(-(wn * np.log(np.maximum(q, 1e-12))).sum() / max(wn.sum(), 1e-12))


def _attempt(config: TrainConfig, seed: int, X, P, Y, tr, va, loss_fn, device, bar, t0, blind: float | None):
    """One training run from ``seed``: (network, learning rate, (best accuracy, its weights, its
    epoch), history, stuck: a start from scratch whose loss stayed near ``blind``, the previous
    move's guess, by ``stuck_shown`` pictures; None: this start runs to the end)."""
    torch.manual_seed(seed)
    if config.pretrained:
        net, _meta = load(config.pretrained)
        lr = FINE_TUNE_LR if config.lr is None else config.lr
    else:
        net = make(config.architecture, X.shape[-1])
        lr = SCRATCH_LR if config.lr is None else config.lr
    net = net.to(device)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    rng = np.random.default_rng(seed)
    best = (-1.0, None, 0)
    history: list[dict] = []
    shown = 0
    for epoch in range(1, config.epochs + 1):
        net.train()
        order = rng.permutation(tr)
        total, n = 0.0, 0
        for k in range(0, len(order), config.batch):
            idx = torch.from_numpy(order[k:k + config.batch]).to(device)
            opt.zero_grad()
            loss = loss_fn(net(X[idx], P[idx]), Y[idx])
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            n += len(idx)
        val = accuracy(net, X[va], P[va], Y[va]) if len(va) else accuracy(net, X[tr], P[tr], Y[tr])
        history.append({"epoch": epoch, "loss": round(total / max(n, 1), 4), "val_accuracy": round(val, 4)})
        if val > best[0]:
            best = (val, {k: v.detach().cpu().clone() for k, v in net.state_dict().items()}, epoch)
        if bar is not None:
            bar.set_postfix(loss=f"{total / max(n, 1):.3f}", val=f"{val:.3f}")
            bar.update(1)
        before, shown = shown, shown + n
        if (blind is not None and not config.pretrained and before < config.stuck_shown <= shown and epoch < config.epochs
                and total / max(n, 1) > 0.95 * blind):
            return net, lr, best, history, True
        if time.perf_counter() - t0 > config.time_limit:
            break
    return net, lr, best, history, False


def confusion(net, X, P, Y) -> list[list[int]]:
    with torch.inference_mode():
        pred = torch.cat([net(X[k:k + 256], P[k:k + 256]).argmax(1) for k in range(0, len(Y), 256)])
    m = np.zeros((len(MOVES), len(MOVES)), int)
    np.add.at(m, (Y.numpy(), pred.numpy()), 1)
    return m.tolist()
