"""A poured bed: it settles, no grain leaves, and resting grains stay at rest (the stiff case)."""

import numpy as np
import pytest

from bandsim.fill import rain
from bandsim.params import RunConfig
from bandsim.runner import prepare

G = 9.81


@pytest.fixture(scope="module")
def settled():
    cfg = RunConfig(n_grains=1000, drum_length=0.05, settle_speed=0.005, seed=7)
    return cfg, prepare(cfg)


def _inside(s, cfg):
    rho = np.hypot(s.pos[:, 0], s.pos[:, 1])
    return (rho <= cfg.R_d).all() and (s.pos[:, 2] > 0).all() and (s.pos[:, 2] < cfg.drum_length).all()


def test_rain_places_grains_without_overlap():
    cfg = RunConfig(n_grains=3000, drum_length=0.1)
    pos, radius, species = rain(cfg, np.random.default_rng(1))
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(2 * cfg.R_L, output_type="ndarray")
    d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    assert (d >= radius[pairs[:, 0]] + radius[pairs[:, 1]]).all()
    assert (species == 0).sum() == cfg.n_small and (species == 1).sum() == cfg.n_large


def test_bed_settles_below_threshold_and_keeps_every_grain(settled):
    cfg, s = settled
    threshold = 0.5 * s.mass.sum() * cfg.settle_speed**2
    assert s.kinetic_energy() < threshold
    assert _inside(s, cfg)
    assert s.worst_overlap < cfg.max_overlap
    # settled: the bed lies in the lower half of the drum
    assert s.pos[:, 1].max() < 0


def test_resting_grains_stay_at_rest_for_1e5_steps(settled):
    """Hard case: the viscous friction branch is ~50x stiffer than dt. In a resting drum the
    kinetic energy must decay and never grow by chatter: KE never exceeds its start value; over the
    last 5e4 steps its median stays below 1e-6 m_S g R_S per grain (rms speed ~ 0.1 mm/s, the
    creep F/gamma_t of the paper's law) and its peak below 1e-4 m_S g R_S per grain (isolated
    slips of creeping grains, measured ~3e-5); spins must not flip sign step to step (chatter)."""
    cfg, s = settled
    s = s  # continue the settled bed
    ke0 = s.kinetic_energy()
    kes = []
    for _ in range(100):
        s.run(1000)
        kes.append(s.kinetic_energy())
    kes = np.array(kes)
    unit = s.n * cfg.mass_small * G * cfg.r_small
    assert kes.max() <= ke0
    assert np.median(kes[50:]) < 1e-6 * unit
    assert kes[50:].max() < 1e-4 * unit
    w0 = s.omega.copy()
    s.run(1)
    w1 = s.omega
    corr = (w0 * w1).sum() / np.sqrt((w0**2).sum() * (w1**2).sum())
    assert corr > 0.9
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
    assert s.n == cfg.n_small + cfg.n_large and (r + s.radius - cfg.R_d < cfg.impact_overlap * cfg.r_small).all()
    assert ((s.pos[:, 2] > 0) & (s.pos[:, 2] < cfg.drum_length)).all()
