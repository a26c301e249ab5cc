"""The end caps' own friction and rotation, and the explicit friction law, at contact level.

A grain pressed onto the cap z = 0 by gravity along -z, far from the cylinder wall (drum radius
0.2 m, grain 5 cm off the axis): only the cap touches it."""

import math

import numpy as np
import pytest

from bandsim.params import SPECIES_SMALL, RunConfig
from bandsim.system import System

G = 9.81


def _on_cap(cfg, vel=(0.0, 0.0, 0.0), x=0.05):
    r = cfg.r_small
    k = cfg.pair_table()["SW"]["k"]
    z0 = r - cfg.mass_small * G / k  # the static overlap
    return System(cfg, np.array([[x, 0.0, z0]]), [r], [SPECIES_SMALL], drum_radius=0.2,
                  drum_length=0.2, gravity=(0.0, 0.0, -G), vel=np.array([vel]))


def _deceleration(cfg, v0=0.3, t=0.05):
    s = _on_cap(cfg, vel=(0.0, v0, 0.0))
    s.run(int(0.005 / s.dt))  # the contact settles
    v1, t1 = s.vel[0, 1], s.time
    s.run(int(t / s.dt))
    return (v1 - s.vel[0, 1]) / (s.time - t1), s


def test_frictionless_cap_exerts_no_tangential_force():
    """mu_cap_s = 0 with mu_sw = 0.5: a grain sliding on the cap keeps its speed and gains no
    spin (to 1e-9 m/s^2 and 1e-9 rad/s); with mu_cap_s = 0.5 it slows at the Coulomb rate."""
    a, s = _deceleration(RunConfig(mu_sw=0.5, mu_cap_s=0.0))
    assert abs(a) < 1e-9
    assert np.abs(s.omega).max() < 1e-9
    # the same slide with friction: sliding, then rolling once v = R w; during the slide the grain
    # decelerates at mu g (the initial 0.3 m/s needs 2/7 v / (mu g) = 17 ms to start rolling)
    s = _on_cap(RunConfig(mu_sw=0.0, mu_cap_s=0.5), vel=(0.0, 0.3, 0.0))
    s.run(int(0.005 / s.dt))
    v1, t1 = s.vel[0, 1], s.time
    s.run(int(0.005 / s.dt))
    assert (v1 - s.vel[0, 1]) / (s.time - t1) == pytest.approx(0.5 * G, rel=1e-2)


def test_resting_grain_on_a_still_cap_feels_no_wall_velocity():
    """caps_rotate = false, the cylinder turning at 0.5 rev/s: a grain at rest on the cap stays at
    rest (below 1e-6 m/s after 0.2 s). With caps that turn, the cap under it moves at Omega x =
    0.157 m/s (at x = 5 cm) along +y; friction makes the grain slide, then roll, and a ball rolling
    on a turntable circles rather than co-rotates: the sliding phase gives it the impulse
    m_t Omega x, so it rolls at (2/7) Omega x, and its heading turns at (2/7) Omega (for a solid
    sphere). Both within 1 % (measured 6e-6 and 1e-9) over 0.02-0.2 s: a 10 % error in the cap's
    velocity or in the moment of inertia (7 % in 2/7) fails it."""
    cfg = RunConfig(caps_rotate=False)
    s = _on_cap(cfg)
    s.omega_drum = cfg.omega_drum
    s.run(int(0.2 / s.dt))
    assert np.abs(s.vel).max() < 1e-6
    turning = _on_cap(RunConfig(caps_rotate=True))
    turning.omega_drum = cfg.omega_drum
    turning.run(int(0.02 / turning.dt))  # the slide ends after (2/7) Omega x / (mu g) = 9 ms
    heading0, t0 = math.atan2(turning.vel[0, 1], turning.vel[0, 0]), turning.time
    turning.run(int(0.18 / turning.dt))
    heading1, t1 = math.atan2(turning.vel[0, 1], turning.vel[0, 0]), turning.time
    assert np.hypot(*turning.vel[0, :2]) == pytest.approx(2 / 7 * cfg.omega_drum * 0.05, rel=1e-2)
    assert (heading1 - heading0) / (t1 - t0) == pytest.approx(2 / 7 * cfg.omega_drum, rel=1e-2)


@pytest.mark.parametrize("theta", [10.0, 25.0])
def test_explicit_law_rolls_like_the_implicit_one_when_resolved(theta):
    """With dt below the friction relaxation time m_t/gamma_t (here dt = t_c/3000 = 0.4 us against
    1.7 us), the explicit law is stable and a grain rolls down the cap-incline at 5/7 g sin(theta)
    within 1 %."""
    th = math.radians(theta)
    cfg = RunConfig(friction_solver="explicit", dt_fraction=3000, mu_sw=0.5, mu_cap_s=0.5)
    r = cfg.r_small
    k = cfg.pair_table()["SW"]["k"]
    z0 = r - cfg.mass_small * G * math.cos(th) / k
    s = System(cfg, np.array([[0.05, 0.0, z0]]), [r], [SPECIES_SMALL], drum_radius=0.2,
               drum_length=0.2, gravity=(G * math.sin(th), 0.0, -G * math.cos(th)))
    s.run(int(0.004 / s.dt))
    v1, t1 = s.vel[0, 0], s.time
    s.run(int(0.008 / s.dt))
    a = (s.vel[0, 0] - v1) / (s.time - t1)
    assert a == pytest.approx(5 / 7 * G * math.sin(th), rel=1e-2)


def test_explicit_law_chatters_at_the_papers_time_step():
    """At dt = t_c/30, 25 times the relaxation time, the explicit law overshoots: a grain rolling
    on the cap reverses its slip velocity at nearly every step (more than 80 % of the steps),
    while the implicit solve keeps one sign (fewer than 5 % of the steps)."""
    th = math.radians(10.0)
    flips = {}
    for law in ("explicit", "implicit"):
        cfg = RunConfig(friction_solver=law, mu_sw=0.5, mu_cap_s=0.5)
        r = cfg.r_small
        k = cfg.pair_table()["SW"]["k"]
        z0 = r - cfg.mass_small * G * math.cos(th) / k
        s = System(cfg, np.array([[0.05, 0.0, z0]]), [r], [SPECIES_SMALL], drum_radius=0.2,
                   drum_length=0.2, gravity=(G * math.sin(th), 0.0, -G * math.cos(th)))
        s.run(500)
        slip = []
        for _ in range(400):
            s.run(1)
            slip.append(s.vel[0, 0] - r * s.omega[0, 1])
        slip = np.array(slip)
        flips[law] = np.mean(np.sign(slip[1:]) != np.sign(slip[:-1]))
    assert flips["explicit"] > 0.8
    assert flips["implicit"] < 0.05
