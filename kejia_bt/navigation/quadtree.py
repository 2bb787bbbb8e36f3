"""A region quadtree with merged homogeneous leaves, stored linearly (Z-order codes and values).

A grid of ``2^depth x 2^depth`` cells is cut into square blocks: a block whose cells all hold
the same value is one leaf, otherwise it splits into four. The leaves are kept as two arrays
sorted along the Z-order (Morton) curve: ``codes[i]`` is the Z-index of leaf i's first cell and
``values[i]`` its value. The leaves tile the curve, so a leaf's size is the gap to the next
code and needs no storage; a point is found by binary search. Memory is
``len(leaves) * (code bytes + value bytes)``, against ``cells * value bytes`` for a plain grid
(Chen et al. 2015's reason for it: large free and unknown areas cost one leaf each).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def _spread(v: np.ndarray) -> np.ndarray:
    """Insert a zero bit between the bits of 16-bit integers."""
    v = v.astype(np.uint64) & 0xFFFF
    v = (v | (v << 8)) & 0x00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F
    v = (v | (v << 2)) & 0x33333333
    v = (v | (v << 1)) & 0x55555555
    return v


def morton(rows, cols) -> np.ndarray:
    """Z-order index of cells: column bits in the even positions, row bits in the odd ones."""
    return _spread(np.asarray(cols)) | (_spread(np.asarray(rows)) << np.uint64(1))


@lru_cache(maxsize=8)
def _zorder(depth: int) -> np.ndarray:
    """The Z-index of every cell of a ``2^depth`` square grid, row-major (cached, read-only)."""
    n = 1 << depth
    r, c = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    z = morton(r, c).astype(np.int64)
    z.setflags(write=False)
    return z


def code_dtype(depth: int) -> np.dtype:
    """The smallest unsigned type that holds the Z-index of every cell."""
    return np.dtype(np.uint16 if depth <= 8 else np.uint32 if depth <= 16 else np.uint64)


def _all_equal4(v: np.ndarray) -> np.ndarray:
    """For each run of four consecutive values: are they equal?"""
    if v.dtype.itemsize == 1:
        words = v.view(np.uint32)
        first = v[::4].view(np.uint8).astype(np.uint32)
        return words == first * np.uint32(0x01010101)
    if v.dtype.itemsize == 2:
        words = v.view(np.uint64)
        first = v[::4].view(np.uint16).astype(np.uint64)
        return words == first * np.uint64(0x0001000100010001)
    v4 = v.reshape(-1, 4)
    return (v4 == v4[:, :1]).all(axis=1)


def _all4(flags: np.ndarray) -> np.ndarray:
    """For each run of four booleans: are they all true?"""
    return flags.view(np.uint32) == np.uint32(0x01010101)


class QuadTree:
    """A linear region quadtree.

    Attributes:
        depth: the tree covers ``2^depth x 2^depth`` cells.
        codes: sorted Z-index of each leaf's first cell (``codes[0] == 0``).
        values: each leaf's value (any numpy dtype; log-odds maps use int8).
    """

    __slots__ = ("depth", "codes", "values")

    def __init__(self, depth: int, codes: np.ndarray, values: np.ndarray) -> None:
        self.depth = depth
        self.codes = codes
        self.values = values

    # -- building --------------------------------------------------------------------------
    @classmethod
    def from_grid(cls, grid: np.ndarray, fill=0, depth: int | None = None) -> QuadTree:
        """Encode a 2D array (rows, cols); cells beyond it, up to the power-of-two square, hold ``fill``."""
        rows, cols = grid.shape
        need = max(1, int(np.ceil(np.log2(max(rows, cols, 1)))))
        depth = need if depth is None else depth
        if depth < need:
            raise ValueError(f"a grid of {grid.shape} needs depth >= {need}, got {depth}")
        n = 1 << depth
        if (rows, cols) != (n, n):
            full = np.full((n, n), fill, dtype=grid.dtype)
            full[:rows, :cols] = grid
            grid = full
        z = np.empty(n * n, dtype=grid.dtype)
        z[_zorder(depth).ravel()] = grid.ravel()
        return cls.from_zorder(depth, z)

    @classmethod
    def from_zorder(cls, depth: int, z: np.ndarray) -> QuadTree:
        """Encode values listed along the Z-order curve, merging homogeneous blocks bottom-up.

        Level by level, a block merges when its four children are leaves of one value; the
        children of a block that does not merge are leaves if they are uniform themselves.
        One-byte values are compared four at a time as 32-bit words.
        """
        codes, vals = [], []
        quad = np.arange(4)
        v = np.ascontiguousarray(z)
        uniform = None  # None: every block of this level is a single cell, hence uniform
        for level in range(depth):
            merged = _all_equal4(v)
            if uniform is not None:
                merged &= _all4(uniform)
            split = np.flatnonzero(~merged)
            children = (split[:, None] * 4 + quad).ravel()
            if uniform is not None:
                children = children[uniform[children]]
            codes.append(children << (2 * level))
            vals.append(v[children])
            v, uniform = np.ascontiguousarray(v[::4]), merged
        if uniform is None or uniform[0]:
            codes.append(np.zeros(1, np.int64))
            vals.append(v[:1])
        code = np.concatenate(codes)
        order = np.argsort(code, kind="stable")
        return cls(depth, code[order].astype(code_dtype(depth)), np.concatenate(vals)[order])

    # -- reading ---------------------------------------------------------------------------
    @property
    def size(self) -> int:
        """Cells along one side."""
        return 1 << self.depth

    def __len__(self) -> int:
        return len(self.codes)

    @property
    def nbytes(self) -> int:
        return int(self.codes.nbytes + self.values.nbytes)

    def leaf_sizes(self) -> np.ndarray:
        """Cells per leaf (a power of four)."""
        return np.diff(self.codes.astype(np.int64), append=1 << (2 * self.depth))

    def leaf_levels(self) -> np.ndarray:
        """Level of each leaf: 0 for a single cell, ``depth`` for the whole square."""
        return (np.log2(self.leaf_sizes()).astype(int)) // 2

    def to_zorder(self) -> np.ndarray:
        return np.repeat(self.values, self.leaf_sizes())

    def to_grid(self, shape: tuple[int, int] | None = None) -> np.ndarray:
        """Decode to a row-major grid (cropped to ``shape``)."""
        grid = self.to_zorder()[_zorder(self.depth)]
        return grid if shape is None else np.ascontiguousarray(grid[: shape[0], : shape[1]])

    def lookup(self, rows, cols) -> np.ndarray:
        """Values at cells (vectorised; cells must lie inside the square)."""
        z = morton(rows, cols).astype(np.int64)
        return self.values[np.searchsorted(self.codes, z, side="right") - 1]

    def copy(self) -> QuadTree:
        # leaves are replaced, never written in place, so sharing the arrays is safe
        return QuadTree(self.depth, self.codes, self.values)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, QuadTree) and self.depth == other.depth and np.array_equal(self.codes, other.codes)
                and np.array_equal(self.values, other.values))

    def __repr__(self) -> str:
        return f"QuadTree(depth={self.depth}, leaves={len(self)}, {self.nbytes} bytes)"
