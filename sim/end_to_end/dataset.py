"""The HDF5 file of ``kejia collect``: its schema, written and read back (and checked).

One file holds one target's labelled pictures::

    images        uint8   (N, S, S, 3)   gripper-camera RGB, S = image_size (64)
    depth         uint16  (N, S, S)      the gripper camera's depth (mm; 0: nothing within its range)
    labels        int8    (N,)           the move that reduces the error (labels.MOVES index)
    prev_actions  int8    (N,)           the previous move a_{t-1} given with the picture
    error         float32 (N, 3)         target - working point, (forward, up, left) in the approach frame (m)
    gripper_pose  float32 (N, 7)         gripper_link's true world pose (x, y, z, qw, qx, qy, qz)
    target_point  float32 (N, 3)         the target's true world point
    camera_mount  float32 (N, 6)         the gripper camera's mount offset (dx, dy, dz m; roll, pitch, yaw rad)
    light         float32 (N, 3)         light scale, ambient, sun direction jitter
    background    float32 (N, 3)         colour shift of the scene's materials (per channel)
    episode       int32   (N,)           the kitchen (reset seed) the picture was taken in

and attributes: ``format`` (:data:`FORMAT`), ``target``, ``moves``, ``seed``, ``radius``,
``tolerance``, ``image_size``, ``randomize_background``/``_light``/``_camera``, ``command``,
``commit``, ``created``. :func:`read` checks all of it and raises :class:`DataError` with one
located line (a missing dataset, a wrong shape, not an HDF5 file at all).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kejia_bt.errors import KejiaError
from sim.end_to_end.labels import MOVES

FORMAT = "kejia-end-to-end-v1"

#: dataset -> (dtype, shape after N; None: the image size)
COLUMNS: dict[str, tuple[str, tuple]] = {
    "images": ("uint8", (None, None, 3)),
    "depth": ("uint16", (None, None)),
    "labels": ("int8", ()),
    "prev_actions": ("int8", ()),
    "error": ("float32", (3,)),
    "gripper_pose": ("float32", (7,)),
    "target_point": ("float32", (3,)),
    "camera_mount": ("float32", (6,)),
    "light": ("float32", (3,)),
    "background": ("float32", (3,)),
    "episode": ("int32", ()),
}
ATTRS = ("format", "target", "moves", "seed", "radius", "tolerance", "image_size", "randomize_background",
         "randomize_light", "randomize_camera", "command", "commit", "created")


class DataError(KejiaError):
    """A data file that cannot be used (one located line)."""


@dataclass
class Samples:
    """The columns of :data:`COLUMNS` as arrays, and the attributes."""

    columns: dict[str, np.ndarray]
    attrs: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.columns["labels"])

    def first(self, n: int) -> Samples:
        """The first ``n`` pictures (the collector's order: whole kitchens, then part of one)."""
        return Samples({k: v[:n] for k, v in self.columns.items()}, dict(self.attrs))

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["columns"][name]
        except KeyError:
            raise AttributeError(name) from None


def write(path: str | Path, columns: dict[str, np.ndarray], attrs: dict) -> None:
    """Write a data file (every column of :data:`COLUMNS`, every attribute of :data:`ATTRS`)."""
    import h5py

    missing = [c for c in COLUMNS if c not in columns] + [a for a in ATTRS if a not in attrs and a != "format"]
    if missing:
        raise ValueError(f"missing {', '.join(missing)}")
    with h5py.File(path, "w") as f:
        for name, (dtype, _shape) in COLUMNS.items():
            data = np.asarray(columns[name], dtype=dtype)
            kw = {"compression": "lzf", "chunks": (min(256, max(1, len(data))), *data.shape[1:])} if name in ("images", "depth") else {}
            f.create_dataset(name, data=data, **kw)
        for key in (*ATTRS, *(k for k in attrs if k not in ATTRS)):  # the schema's, then any extra
            value = FORMAT if key == "format" else attrs[key]
            f.attrs[key] = json.dumps(value) if isinstance(value, list | tuple | dict) else value


def read(path: str | Path) -> Samples:
    """Read and check a data file; :class:`DataError` says what is wrong with it, located."""
    import h5py

    from kejia_bt.inputs import file_problem

    path = Path(path)
    problem = file_problem(path, "data file") if path.exists() else f"{path}: no such data file"
    if problem and "bytes: a data file may have" not in problem:  # (data files may be large)
        raise DataError(problem)
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise DataError(f"{path}: not an HDF5 data file ({str(exc).splitlines()[0][:120]})") from None
    with f:
        fmt = f.attrs.get("format")
        if fmt != FORMAT:
            raise DataError(f"{path}: attribute format is {fmt!r}, not {FORMAT!r} (not a file of kejia collect)")
        attrs = {}
        for key in ATTRS:
            if key not in f.attrs:
                raise DataError(f"{path}: attribute {key} missing")
            value = f.attrs[key]
            value = value.item() if isinstance(value, np.generic) else value
            if key == "moves":
                value = json.loads(value)
            attrs[key] = value
        for key in f.attrs:  # any extra (the collector's sampling parameters, its timing)
            if key not in attrs:
                value = f.attrs[key]
                attrs[key] = value.item() if isinstance(value, np.generic) else value
        if tuple(attrs["moves"]) != MOVES:
            raise DataError(f"{path}: attribute moves is {attrs['moves']}, not {list(MOVES)}")
        size = int(attrs["image_size"])
        columns = {}
        n = None
        for name, (dtype, shape) in COLUMNS.items():
            if name not in f:
                raise DataError(f"{path}: dataset /{name} missing")
            d = f[name]
            want = tuple(size if s is None else s for s in shape)
            if not isinstance(d, h5py.Dataset) or d.dtype != np.dtype(dtype) or d.shape[1:] != want:
                got = f"{d.dtype} {d.shape}" if isinstance(d, h5py.Dataset) else "a group"
                raise DataError(f"{path}: dataset /{name} is {got}, not {dtype} (N, {', '.join(map(str, want))})".replace(", )", ")"))
            if n is None:
                n = d.shape[0]
            elif d.shape[0] != n:
                raise DataError(f"{path}: dataset /{name} has {d.shape[0]} rows, /images {n}")
            try:
                columns[name] = d[()]
            except OSError as exc:
                raise DataError(f"{path}: dataset /{name} cannot be read ({str(exc).splitlines()[0][:120]})") from None
        if not n:
            raise DataError(f"{path}: no samples")
        for name in ("labels", "prev_actions"):
            bad = np.flatnonzero((columns[name] < 0) | (columns[name] >= len(MOVES)))
            if len(bad):
                raise DataError(f"{path}: /{name}[{bad[0]}] is {columns[name][bad[0]]}, not a move 0-{len(MOVES) - 1}")
    return Samples(columns, attrs)
