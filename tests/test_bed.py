"""A poured bed: it settles, no grain leaves, and resting grains stay at rest (the stiff case)."""

import numpy as np
import pytest

from bandsim.fill import rain
from bandsim.params import SPECIES_LARGE, RunConfig
from bandsim.runner import prepare
from mechanics import mechanical_energy

G = 9.81


@pytest.fixture(scope="module")
def settled():
    cfg = RunConfig(n_grains=1000, drum_length=0.05, settle_speed=0.005, seed=7)
    return cfg, prepare(cfg)


def _inside(s, cfg):
    rho = np.hypot(s.pos[:, 0], s.pos[:, 1])
    return (rho <= cfg.resolved.drum_radius).all() and (s.pos[:, 2] > 0).all() and (s.pos[:, 2] < cfg.drum_length).all()


def _weight_on_cylinder_springs(s, cfg):
    """Upward (+y) sum of the cylinder's elastic normal forces k delta n over the bed's weight M g:
    overlaps from the positions; k, the grains' masses and g from the config (the engine's forces
    and masses are not read)."""
    table = cfg.pair_table()
    large = s.species == SPECIES_LARGE
    k = np.where(large, table["LW"]["k"], table["SW"]["k"])
    rho = np.hypot(s.pos[:, 0], s.pos[:, 1])
    delta = rho + s.radius - cfg.resolved.drum_radius
    touching = delta > 0
    lift = np.sum(k[touching] * delta[touching] * -s.pos[touching, 1] / rho[touching])
    weight = (np.sum(large) * cfg.mass_large + np.sum(~large) * cfg.mass_small) * cfg.gravity
    return lift / weight


# The settled bed carries its weight on the cylinder's springs: the normal forces' upward sum lies
# within [0.95, 1.02] M g. The rest of the weight hangs on the cylinder's friction (measured 0.9 %
# of it when settling ends, 2.9 % after 1e5 more resting steps as the heap creeps onto the wall),
# and the bed as a whole accelerates at about 1 % of g. A 10 % error in the walls' k (0.90 M g),
# in gravity or in the grains' masses (1.07-1.09 M g) fails it.
WEIGHT_ON_SPRINGS = (0.95, 1.02)


def test_rain_places_grains_without_overlap():
    cfg = RunConfig(n_grains=3000, drum_length=0.1)
    pos, radius, species = rain(cfg, np.random.default_rng(1))
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(2 * cfg.resolved.r_large, output_type="ndarray")
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    assert (d >= radius[pairs[:, 0]] + radius[pairs[:, 1]]).all()
    assert (species == 0).sum() == cfg.n_small and (species == 1).sum() == cfg.n_large


def test_settled_bed_carries_its_weight_and_keeps_every_grain(settled):
    """Settled, judged apart from the settling loop's own exit test (kinetic energy): the cylinder's
    springs carry the bed's weight (WEIGHT_ON_SPRINGS) and the bed as a whole is not accelerating
    (the total force on it, weight included, below 3 % of M g; measured 1.2 %). Every grain stays
    inside, no overlap reaches the bound, and the bed lies in the lower half of the drum."""
    cfg, s = settled
    lo, hi = WEIGHT_ON_SPRINGS
    assert lo < _weight_on_cylinder_springs(s, cfg) < hi
    assert np.linalg.norm(s.force.sum(axis=0)) < 0.03 * s.mass.sum() * G
    assert _inside(s, cfg)
    assert s.worst_overlap < cfg.max_overlap
    assert s.pos[:, 1].max() < 0


def test_resting_grains_stay_at_rest_for_1e5_steps(settled):
    """Hard case: the viscous friction branch is ~50x stiffer than dt, and an explicit solve of it
    chatters. In a resting drum, over 1e5 steps sampled every 1e3:
    - the mechanical energy (kinetic + gravitational + elastic) never grows from one sample to the
      next (tolerance 1e-9 J; measured: it falls by at least 3e-7 J per sample, for seeds 5 and 7
      and for the chattering explicit law alike);
    - the bed comes to rest: the least kinetic energy over the last 5e4 steps is below
      1e-6 m_S g R_S per grain (measured 5e-8 to 1.5e-7 for seeds 1-5 and 7; the explicit law
      keeps it at 2.6e-4). Creep (s = F/gamma_t) lets a grain slip now and then, so single samples
      may rise well above that, even above the settled bed's energy (seed 5: 1.16 times it);
    - spins keep their sign from one step to the next: the lag-1 correlation of the spins over 20
      single steps stays above 0.99 (measured 0.9996 to 1.0000 for those seeds; the explicit law
      gives -0.73);
    - the bed still carries its weight on the cylinder's springs (WEIGHT_ON_SPRINGS; measured
      0.971 to 0.984) and every grain stays inside."""
    cfg, s = settled
    s.run(1)  # the energy needs the forces of a step
    energy = [mechanical_energy(s)]
    kes = []
    for _ in range(100):
        s.run(1000)
        energy.append(mechanical_energy(s))
        kes.append(s.kinetic_energy())
    unit = s.n * cfg.mass_small * G * cfg.r_small
    assert np.diff(energy).max() < 1e-9
    assert min(kes[50:]) < 1e-6 * unit
    lo, hi = WEIGHT_ON_SPRINGS
    assert lo < _weight_on_cylinder_springs(s, cfg) < hi
    lag1 = []
    for _ in range(20):
        w0 = s.omega.copy()
        s.run(1)
        w1 = s.omega
        lag1.append((w0 * w1).sum() / np.sqrt((w0**2).sum() * (w1**2).sum()))
    assert min(lag1) > 0.99
    assert _inside(s, cfg)


@pytest.mark.parametrize("dt_fraction", [5, 10, 15, 30])
@pytest.mark.parametrize("drum_radius, fill", [(0.096, 0.2), (0.096, 0.5), (0.0144, 0.5), (0.2, 0.1)])
def test_fill_settles_in_any_drum_at_any_accepted_time_step(drum_radius, fill, dt_fraction):
    """Pouring and settling never trip the derived overlap bound: the paper's drum at 20 % and
    50 % fill, the narrowest drum the schema accepts (3 R_L) and a 20 cm one, in a 2 cm slice,
    at the coarsest dt the engine accepts (t_c/5) up to the paper's (t_c/30). The worst overlap
    stays below the fastest-impact estimate itself (impact_overlap), not only below the bound."""
    from bandsim.runner import prepare

    cfg = RunConfig(drum_radius=drum_radius, drum_length=0.02, fill_fraction=fill,
                    dt_fraction=dt_fraction, seed=3)
    s = prepare(cfg)
    assert s.worst_overlap < cfg.impact_overlap
    r = np.hypot(s.pos[:, 0], s.pos[:, 1])
    assert s.n == cfg.n_small + cfg.n_large and (r + s.radius - cfg.resolved.drum_radius < cfg.impact_overlap * cfg.r_small).all()
    assert ((s.pos[:, 2] > 0) & (s.pos[:, 2] < cfg.drum_length)).all()
