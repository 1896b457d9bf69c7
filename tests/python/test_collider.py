"""The neighbour list against a second method: every pair closer than a_i + a_j + skin (nearest
periodic image), found by comparing all N² pairs, is listed and nothing else is, for periodic cells
of two and more collider cells per axis, for drifted positions, shuffled orders and boxes, and for
the builds inside a run, which the threads share."""
import numpy as np
import pytest

import healdem
from scenes import engines, read_packing


def brute_force(pos, radii, skin, box=None):
    """The pairs (i < j) within reach, and those within 1e-9 of it (either answer is right)."""
    d = pos[:, None, :] - pos[None, :, :]
    if box is not None:
        d -= box * np.round(d / box)
    dist = np.linalg.norm(d, axis=2)
    reach = radii[:, None] + radii[None, :] + skin
    i, j = np.triu_indices(len(pos), 1)
    inside = dist[i, j] < reach[i, j]
    edge = np.abs(dist[i, j] - reach[i, j]) < 1e-9 * reach[i, j]
    as_set = lambda m: set(zip(i[m].tolist(), j[m].tolist()))
    return as_set(inside & ~edge), as_set(edge)


def listed_pairs(pos, radii, skin, box=None, walls=False, threads=0):
    """The pairs listed by the build at a run's start (one thread), or with `threads`, by builds
    inside a run on that many threads (a rebuild every step), with the positions they were made at."""
    s = healdem.Scene()
    s.log = None
    s.add_material(healdem.HealMat(kc=0.0, mu=0.0))
    s.add_spheres(pos, radii)
    if box is not None:
        s.set_periodic(box)
    elif walls:
        lo, hi = pos.min(axis=0) - radii.max(), pos.max(axis=0) + radii.max()
        s.set_box(lo, hi)
    s.engines = engines(collider=healdem.Collider(skin=skin, rebuild_every=1 if threads else 0), adopt=True)
    s.dt = 1e-9  # the list is built from the positions as given; the step barely moves them
    if threads:
        s.threads = threads
        s.run(3)
        assert s.engines[1].rebuilds == 4
        before = np.array(s.pos) - 1e-9 * np.array(s.vel)  # the last build's positions (leapfrog)
    else:
        s.run(1)
        assert s.engines[1].rebuilds == 1
        before = pos
    return set(map(tuple, np.sort(s.contact_pairs, axis=1).tolist())), before


def check(pos, radii, skin, box=None, walls=False, threads=0):
    got, built = listed_pairs(pos, radii, skin, box, walls, threads)
    sure, edge = brute_force(built, radii, skin, box)
    assert sure <= got, f"missing pairs: {sorted(sure - got)[:5]}"
    assert got <= sure | edge, f"pairs beyond reach: {sorted(got - sure - edge)[:5]}"
    return len(sure)


@pytest.mark.parametrize("skin", [0.001, 0.004])
def test_the_reference_packing_lists_every_pair_within_reach(skin):
    pos, radii, box = read_packing()
    assert check(pos, radii, skin, box) > 7000


@pytest.mark.parametrize("edge_over_reach", [2.05, 2.6, 3.4, 4.2])
def test_a_cell_of_two_or_three_collider_cells_per_axis_finds_each_image_once(edge_over_reach):
    """Edges from 2 to 4 longest reaches: an axis of two cells holds its neighbour twice, with two
    wraps; pairs across every face, edge and corner of the cell."""
    rng = np.random.default_rng(7)
    radii = rng.uniform(0.003, 0.006, 60)
    skin = 0.002
    L = edge_over_reach * (2 * radii.max() + skin)
    box = np.array([L, 1.1 * L, 1.3 * L])
    pos = rng.uniform(0, 1, (60, 3)) * box
    assert check(pos, radii, skin, box) > 0


def test_positions_drifted_by_whole_cells_give_the_same_pairs():
    pos, radii, box = read_packing()
    rng = np.random.default_rng(2)
    drifted = pos + box * rng.integers(-1000, 1000, pos.shape)
    assert listed_pairs(drifted, radii, 0.001, box)[0] == listed_pairs(pos, radii, 0.001, box)[0]


def test_a_shuffled_order_lists_the_same_pairs():
    pos, radii, box = read_packing()
    order = np.random.default_rng(5).permutation(len(pos))
    shuffled = listed_pairs(pos[order], radii[order], 0.001, box)[0]
    mapped = {tuple(sorted((int(order[i]), int(order[j])))) for i, j in shuffled}
    assert mapped == listed_pairs(pos, radii, 0.001, box)[0]


@pytest.mark.parametrize("walls", [False, True])
def test_a_scene_without_a_periodic_cell_lists_every_pair_within_reach(walls):
    """A gas in a slab (far more cells along x than across): the grid spans the particles."""
    rng = np.random.default_rng(9)
    n = 400
    radii = rng.uniform(0.003, 0.007, n)
    pos = rng.uniform(0, 1, (n, 3)) * [0.6, 0.08, 0.05]
    assert check(pos, radii, 0.003, walls=walls) > 100


@pytest.mark.parametrize("threads", [2, 3])
def test_builds_inside_a_run_shared_by_threads_list_every_pair_within_reach(threads):
    """Each thread bins, searches and sorts its share (Collider::build): the same list as all N²."""
    pos, radii, box = read_packing()
    assert check(pos, radii, 0.001, box, threads=threads) > 7000
    rng = np.random.default_rng(11)
    n = 400
    gas_radii = rng.uniform(0.003, 0.007, n)
    gas = rng.uniform(0, 1, (n, 3)) * [0.6, 0.08, 0.05]
    assert check(gas, gas_radii, 0.003, walls=True, threads=threads) > 100
