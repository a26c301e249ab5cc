"""The engine's machinery against independent references: the neighbour list against a KD-tree,
the parallel blocks against one block, the thread count against the bits, momentum against
Newton's third law."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from bandsim.fill import rain
from bandsim.params import RunConfig
from bandsim.system import System


@pytest.fixture(scope="module")
def dense_bed():
    """A poured, partly settled bed of ~3,000 grains in a 6 cm x 20 cm drum, rotating."""
    cfg = RunConfig(n_grains=3000, drum_radius=0.06, drum_length=0.2, mu_ss=0.3, mu_ll=0.6)
    pos, radius, species = rain(cfg, np.random.default_rng(4))
    s = System(cfg, pos, radius, species)
    s.run(3000)  # the gas has fallen: a dense bed with many contacts
    s.omega_drum = cfg.omega_drum
    s.run(200)
    return cfg, s


def _copy(cfg, s, **kw):
    """A System in the state of s (same grains, same memory order), built with overrides; its
    blocks (perhaps another number of them) are assigned afresh at a list rebuild."""
    state = dict(s.state())
    c = System(cfg, s.pos, s.radius, s.species, **kw)
    state["block_start"] = c.block_start
    state["need_rebuild"] = np.ones(1, dtype=np.int64)
    c.load_state(state)
    return c


def test_neighbour_list_holds_every_pair_within_cutoff(dense_bed):
    cfg, s = dense_bed
    s.need_rebuild[0] = 1
    s.run(1)
    at_build = s.kin[:, 13:16]  # positions the list was built from
    listed = set()
    for i in range(s.n):
        for j in s.nbr[s.row_start[i]:s.row_start[i + 1]]:
            assert j > i  # a half list in memory order
            listed.add((i, int(j)))
    r = s.radius
    cand = cKDTree(at_build).query_pairs(2 * r.max() + s.skin, output_type="ndarray")
    d = np.linalg.norm(at_build[cand[:, 0]] - at_build[cand[:, 1]], axis=1)
    within = cand[d < r[cand[:, 0]] + r[cand[:, 1]] + s.skin]
    truth = set(map(tuple, np.sort(within, axis=1).tolist()))
    assert len(truth) > 3 * s.n  # a dense bed
    assert listed == truth


def test_blocks_give_the_forces_of_one_block(dense_bed):
    """Forces and torques of one step with 1 block and with the grid's blocks (contacts across
    block boundaries, added by the block before in the other colour) agree to rounding:
    relative 1e-12 of the largest."""
    cfg, s = dense_bed
    one = _copy(cfg, s, blocks=1)
    many = _copy(cfg, s)
    assert many.n_blocks >= 4
    one.run(1)
    many.run(1)
    np.testing.assert_array_equal(one.grain_id, many.grain_id)
    # many contacts cross a block boundary: the path between colours is exercised
    crossing = sum(int(np.sum(many.nbr[many.row_start[lo]:many.row_start[hi]] >= hi))
                   for lo, hi in zip(many.block_start[:-1], many.block_start[1:]))
    assert crossing > 100
    for a, b in ((one.force, many.force), (one.torque, many.torque)):
        scale = np.abs(a).max()
        assert np.abs(a - b).max() <= 1e-12 * scale


def test_same_bits_for_any_thread_count(dense_bed):
    cfg, s = dense_bed
    runs = []
    for threads in (1, 2):
        c = _copy(cfg, s, threads=threads)
        c.run(500)  # with rebuilds
        runs.append(c)
    np.testing.assert_array_equal(runs[0].xr, runs[1].xr)
    np.testing.assert_array_equal(runs[0].kin, runs[1].kin)
    np.testing.assert_array_equal(runs[0].ft_pair, runs[1].ft_pair)


def test_pair_forces_conserve_momentum():
    """No gravity, no wall contact (a gas in the middle of a wide drum): total momentum is
    conserved to rounding, 1e-12 of the sum of |m v|, over 2,000 steps with collisions. A reaction
    10 % off the action (any error in Newton's third law above rounding) fails it."""
    cfg = RunConfig(n_grains=600, drum_radius=0.2, drum_length=0.4)
    rng = np.random.default_rng(2)
    pos, radius, species = rain(cfg.replace(drum_radius=0.05, drum_length=0.1), rng)
    pos[:, 2] += 0.15
    vel = rng.normal(0.0, 0.2, pos.shape)
    s = System(cfg, pos, radius, species, gravity=(0.0, 0.0, 0.0), vel=vel)
    p0 = (s.mass[:, None] * s.vel).sum(axis=0)
    s.run(2000)
    p1 = (s.mass[:, None] * s.vel).sum(axis=0)
    assert not s.near_wall.any()
    assert np.abs(p1 - p0).max() <= 1e-12 * (s.mass * np.linalg.norm(s.vel, axis=1)).sum()


def test_in_situ_profile_times_the_same_steps_as_one_call(dense_bed):
    """bench.in_situ_steps runs the real steps one call each: the same bits as one call of them all
    (so the profile times the run a study makes), every step and rebuild counted, and its split
    (a step without a rebuild plus the rebuild's extra) adds up to the whole step."""
    from bandsim.bench import in_situ_steps

    cfg, s = dense_bed
    one_call, stepped = _copy(cfg, s), _copy(cfg, s)
    r1 = one_call.rebuilds
    one_call.run(300)
    r0, n0 = stepped.rebuilds, stepped.steps
    q = in_situ_steps(stepped, 300)
    np.testing.assert_array_equal(one_call.xr, stepped.xr)
    np.testing.assert_array_equal(one_call.kin, stepped.kin)
    np.testing.assert_array_equal(one_call.ft_pair, stepped.ft_pair)
    assert stepped.steps - n0 == q["steps"] == 300
    assert q["rebuilds"] == stepped.rebuilds - r0 == one_call.rebuilds - r1 >= 2
    assert q["plain_step_ns_per_grain"] > 0 and q["call_overhead_ns_per_grain"] > 0
    whole = q["plain_step_ns_per_grain"] + q["rebuild_extra_ns_per_grain_step"]
    assert whole == pytest.approx(q["step_ns_per_grain_step"], rel=1e-9)
