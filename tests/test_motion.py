"""Single-grain and many-grain motion against mechanics: rolling, sliding, energy, the corner."""

import math

import numpy as np
import pytest

from bandsim.params import SPECIES_LARGE, SPECIES_SMALL, RunConfig
from bandsim.system import System
from mechanics import mechanical_energy

G = 9.81


def _incline(mu, theta_deg, species=SPECIES_SMALL, t_run=0.12):
    """A grain on the end cap z = 0 used as an incline: gravity tilted by theta in the x-z plane.
    Returns the measured acceleration along x (m/s^2), from the velocity gain after a settling time."""
    cfg = RunConfig(mu_sw=mu, mu_lw=mu)
    th = math.radians(theta_deg)
    g = (G * math.sin(th), 0.0, -G * math.cos(th))
    r = cfg.r_small if species == SPECIES_SMALL else cfg.resolved.r_large
    m = cfg.density * 4 / 3 * math.pi * r**3
    k = cfg.k0 * r / cfg.r0
    z0 = r - m * G * math.cos(th) / k  # static overlap
    s = System(cfg, np.array([[-0.08, 0.0, z0]]), [r], [species], drum_radius=0.1,
               drum_length=0.1, gravity=g)
    s.run(int(0.02 / s.dt))
    v1, t1 = s.vel[0, 0], s.time
    s.run(int(t_run / s.dt))
    return (s.vel[0, 0] - v1) / (s.time - t1), s


@pytest.mark.parametrize("species", [SPECIES_SMALL, SPECIES_LARGE])
@pytest.mark.parametrize("theta", [10.0, 25.0])
def test_rolls_without_slipping_when_friction_suffices(species, theta):
    """Rolling needs mu >= (2/7) tan(theta): 0.05 at 10 deg, 0.13 at 25 deg. The acceleration is
    g sin(theta) / (1 + I/(m R^2)) = 5/7 g sin(theta), within 1 % (measured 1e-13): a 10 % error
    in g fails it, and one in the moment of inertia I (2.8 % in the acceleration) too. The grain
    creeps at the slip of the paper's viscous branch, s = F_t/gamma_t with F_t = 2/7 m g sin(theta),
    within 1 % (measured 1e-11): a 10 % error in gamma_t fails it."""
    a, s = _incline(mu=0.5, theta_deg=theta, species=species)
    assert a == pytest.approx(5 / 7 * G * math.sin(math.radians(theta)), rel=1e-2)
    slip = s.vel[0, 0] - s.radius[0] * s.omega[0, 1]
    friction = 2 / 7 * G * math.sin(math.radians(theta)) / s.inv_mass[0]
    assert slip == pytest.approx(friction / RunConfig().gamma_t, rel=1e-2)
    assert abs(slip) < 1e-3 * abs(s.vel[0, 0])  # rolling: the surface speed matches


@pytest.mark.parametrize("theta", [25.0, 40.0])
def test_slides_when_friction_is_too_small(theta):
    """mu = 0.05 < (2/7) tan(theta): the grain slides, and friction decelerates it by
    mu g cos(theta): g sin(theta) - a, over g cos(theta), is mu within 1 % (measured 1e-12). The
    friction term alone is compared, as it is only 6-11 % of g sin(theta): a 10 % error in mu
    fails it; one in g fails the acceleration itself (within 1 %)."""
    mu = 0.05  # < (2/7) tan(theta)
    th = math.radians(theta)
    a, s = _incline(mu=mu, theta_deg=theta)
    assert a == pytest.approx(G * (math.sin(th) - mu * math.cos(th)), rel=1e-2)
    assert (G * math.sin(th) - a) / (G * math.cos(th)) == pytest.approx(mu, rel=1e-2)
    assert s.vel[0, 0] - s.radius[0] * s.omega[0, 1] > 0.05  # it slides


def _lattice_gas(cfg, drum_radius, drum_length, speed, seed):
    h = 2 * cfg.resolved.r_large * 1.05
    pts = [(x, y, z)
           for x in np.arange(-drum_radius + h, drum_radius - h, h)
           for y in np.arange(-drum_radius + h, drum_radius - h, h)
           for z in np.arange(h / 2, drum_length - h / 2, h)
           if x * x + y * y < (drum_radius - h) ** 2]
    rng = np.random.default_rng(seed)
    pos = np.array(pts)
    species = (rng.random(len(pos)) < 0.5).astype(np.int64)
    radius = np.where(species == SPECIES_LARGE, cfg.resolved.r_large, cfg.r_small)
    vel = rng.normal(0.0, speed, (len(pos), 3))
    omega = rng.normal(0.0, speed / cfg.r_small, (len(pos), 3))
    return pos, radius, species, vel, omega


def test_energy_conserved_without_damping_and_friction():
    """gamma0 = 0, mu = 0, no gravity, resting drum: dense random gas (~300 grains, solid fraction
    ~0.3, 0.1 m/s). Tolerance 1e-4 relative over 1e4 steps at N_dt = 60 (at N_dt = 30 the
    Verlet energy fluctuation measured 1.4e-4, as (omega dt)^2 predicts). The elastic energy is
    counted as k delta^2 / 2 with the pair table's k: a contact force 10 % off k delta breaks the
    balance and fails it."""
    cfg = RunConfig(gamma0=0.0, mu_ss=0.0, mu_ll=0.0, mu_sl=0.0, mu_sw=0.0, mu_lw=0.0, dt_fraction=60)
    pos, radius, species, vel, omega = _lattice_gas(cfg, 0.05, 0.08, 0.1, seed=3)
    assert len(pos) > 250
    s = System(cfg, pos, radius, species, drum_radius=0.05, drum_length=0.08,
               gravity=(0.0, 0.0, 0.0), vel=vel, omega=omega)
    s.run(1)
    e0 = mechanical_energy(s)
    errs = []
    for _ in range(100):
        s.run(100)
        errs.append(abs(mechanical_energy(s) / e0 - 1))
    assert s.steps == 10_001
    assert max(errs) < 1e-4
    # spins never change without friction
    np.testing.assert_array_equal(s.by_id(s.omega), omega)


def test_corner_contact_balances_both_walls():
    """A grain pressed into the corner of cylinder and end cap by gravity pointing into it comes to
    rest with each wall's spring carrying its component of the weight (frictionless walls: with
    friction the split between the two walls is statically indeterminate): each overlap is
    m g / (sqrt(2) k) within 0.1 %, so a 10 % error in the walls' k or in gravity fails it."""
    cfg = RunConfig(mu_sw=0.0, mu_lw=0.0)
    r = cfg.resolved.r_large
    g = (0.0, -G / math.sqrt(2), -G / math.sqrt(2))
    rd = 0.05
    s = System(cfg, np.array([[0.0, -(rd - r) + 1e-4, r + 2e-4]]), [r],
               [SPECIES_LARGE], drum_radius=rd, drum_length=0.05, gravity=g)
    s.run(int(0.6 / s.dt))
    m = 1 / s.inv_mass[0]
    k = cfg.k0 * r / cfg.r0
    delta_expected = m * G / math.sqrt(2) / k
    rho = math.hypot(s.pos[0, 0], s.pos[0, 1])
    assert rho + r - rd == pytest.approx(delta_expected, rel=1e-3)
    assert r - s.pos[0, 2] == pytest.approx(delta_expected, rel=1e-3)
    assert np.abs(s.vel).max() < 1e-5
