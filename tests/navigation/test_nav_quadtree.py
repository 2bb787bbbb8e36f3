"""The linear region quadtree: exact round trips, merged leaves, less memory than a grid."""

from __future__ import annotations

import numpy as np
import pytest

from kejia_bt.navigation.floorplan import two_room_flat
from kejia_bt.navigation.occupancy import OccupancyMap, pack_offsets, unpack_offsets
from kejia_bt.navigation.quadtree import QuadTree, morton


@pytest.mark.parametrize("shape", [(1, 1), (2, 3), (37, 50), (64, 64), (130, 70)])
@pytest.mark.parametrize("dtype", [np.int8, np.int16, np.float32])
def test_round_trip_is_exact(shape, dtype):
    rng = np.random.default_rng(sum(shape))
    grid = rng.integers(-2, 3, shape).astype(dtype)
    grid[: shape[0] // 2, : shape[1] // 2] = 1  # a homogeneous block among noise
    tree = QuadTree.from_grid(grid)
    assert np.array_equal(tree.to_grid(shape), grid)
    r, c = rng.integers(0, shape[0], 200), rng.integers(0, shape[1], 200)
    assert np.array_equal(tree.lookup(r, c), grid[r, c])


def test_homogeneous_blocks_merge_and_leaves_tile_the_square():
    grid = np.zeros((64, 64), np.int8)
    assert len(QuadTree.from_grid(grid)) == 1
    grid[40, 7] = 5  # one odd cell: one leaf per level for it and its three siblings
    tree = QuadTree.from_grid(grid)
    assert len(tree) == 1 + 3 * 6
    assert tree.leaf_sizes().sum() == 64 * 64
    # no four sibling leaves of one size hold one value (they would have merged)
    sizes, codes = tree.leaf_sizes(), tree.codes.astype(np.int64)
    for i in range(len(tree) - 3):
        if codes[i] % (4 * sizes[i]) == 0 and (sizes[i : i + 4] == sizes[i]).all():
            assert len(set(tree.values[i : i + 4].tolist())) > 1


def test_morton_interleaves_bits():
    assert morton(np.array([0, 0, 1, 1, 2]), np.array([0, 1, 0, 1, 0])).tolist() == [0, 1, 2, 3, 8]


def test_hit_offsets_pack_and_unpack():
    dx, dy = np.array([-0.5, 0.0, 0.25, 0.49]), np.array([0.5, -0.3, 0.0, -0.5])
    ux, uy = unpack_offsets(pack_offsets(dx, dy))
    assert np.allclose(ux, dx, atol=1 / 254) and np.allclose(uy, dy, atol=1 / 254)


def test_a_flat_costs_far_less_than_a_grid():
    m = OccupancyMap.from_floorplan(two_room_flat(), resolution=0.05)
    assert m.nbytes < m.grid_nbytes / 3  # 18 kB against 84 kB for this flat
    back = OccupancyMap(m.geometry, QuadTree.from_grid(m.logodds(), depth=m.tree.depth), m.model, m.hits)
    assert np.array_equal(back.ternary(), m.ternary())


def test_the_package_needs_no_simulator():
    import subprocess
    import sys

    code = "import sys, kejia_bt.navigation; print(sorted({'sapien', 'mani_skill', 'torch'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"
