"""Contact law, verified one impact at a time against analytical solutions (bandsim collide).

Expected values: the linear spring-dashpot clipped at zero (the engine's law; see
params.spring_dashpot) and, for oblique impacts, the impulse solution of the paper's friction law.

Each tolerance is set so that a 10 % error in the constant behind the quantity fails it. The
restitution is compared as ln e (proportional to the damping: a 10 % error in gamma0 moves ln e
by ~10 % but e_SS by only 0.37 %), within 3 % (measured: at most 1.1 %, SS at N_dt = 30); the
contact time and the largest overlap, which move by ~5 % for a 10 % error in k, within 0.5 %
(measured: at most 0.17 %); the tangential impulse within 1 % of itself (measured: 0.064 %).
"""

import json
import math
import subprocess
import sys

import pytest

from bandsim.collide import collide
from bandsim.params import RunConfig

PAIRS = ["SS", "SL", "LL", "SW", "LW"]


LN_E_REL = 3e-2  # on ln e (module doc)


def _ln_e(r, key="e_measured"):
    return math.log(r[key])


@pytest.mark.parametrize("pair", PAIRS)
def test_normal_impact_restitution_and_duration(pair):
    """ln e within 3 % (a 10 % error in gamma fails it), t_c and the largest overlap within 0.5 %
    (a 10 % error in k moves both by ~5 %)."""
    r = collide(pair, speed=0.5, dt_fraction=30)
    assert _ln_e(r) == pytest.approx(_ln_e(r, "e_expected"), rel=LN_E_REL)
    assert r["contact_time"] == pytest.approx(r["contact_time_expected"], rel=5e-3)
    assert r["max_overlap_ratio"] == pytest.approx(r["max_overlap_expected"], rel=5e-3)


# (mu_wall, angle deg, spin rad/s, regime)
OBLIQUE = [
    (0.5, 10, 0.0, "rolling"),
    (0.5, 45, 0.0, "rolling"),
    (0.1, 20, 0.0, "rolling"),
    (0.1, 45, 0.0, "sliding"),
    (0.1, 60, 0.0, "sliding"),
    (0.1, 80, 0.0, "sliding"),
    (0.1, 30, 300.0, "sliding"),
    (0.1, 30, -300.0, "sliding"),
    (0.3, 0, 2000.0, "sliding"),
    (0.3, 0, 200.0, "rolling"),
]


IMPULSE_REL = 1e-2  # of the tangential impulse itself (module doc)


@pytest.mark.parametrize("pair", ["SW", "LW"])
@pytest.mark.parametrize("mu, angle, spin, regime", OBLIQUE)
def test_oblique_wall_impact_against_impulse_solution(pair, mu, angle, spin, regime):
    """The tangential impulse J_t of the impulse solution, per regime: sliding throughout,
    |J_t| = mu (1 + e) m v_n (Coulomb); rolling (sticking) before the grain leaves,
    |J_t| = m_t |s0|, m_t = 2m/7, s0 = v_t - R w the initial sliding velocity. The tangential
    velocity change must match J_t/m, and the surface speed change R dw must match R^2 J_t/I,
    each within 1 % of itself (measured: at most 0.064 %, SW, mu = 0.1 at 20 degrees). A 10 %
    error in mu fails the sliding cases; one in the moment of inertia I (which sets m_t, and
    R dw in sliding) fails both regimes."""
    cfg = RunConfig(mu_sw=mu, mu_lw=mu)
    r = collide(pair, speed=0.5, angle_deg=angle, spin=spin, config=cfg)
    assert r["regime"] == regime
    r_grain = cfg.r_small if pair == "SW" else cfg.resolved.r_large
    theta = math.radians(angle)
    v_n, v_t = 0.5 * math.cos(theta), 0.5 * math.sin(theta)
    m_t_over_m = 2.0 / 7.0
    s0 = v_t - r_grain * spin
    e = r["e_expected"]
    impulse = mu * (1 + e) * v_n if regime == "sliding" else m_t_over_m * abs(s0)  # |J_t| / m (m/s)
    # the regime's own expectation agrees with the collide module's impulse solution
    assert abs(r["tangential_velocity_expected"] - v_t) == pytest.approx(impulse, rel=1e-12)
    assert r["tangential_velocity"] - v_t == pytest.approx(r["tangential_velocity_expected"] - v_t,
                                                           rel=IMPULSE_REL)
    # R dw = R^2 J_t / I = (5/2) J_t / m for a solid sphere
    surface = r_grain * (r["spin_after"] - spin)
    surface_expected = r_grain * (r["spin_expected"] - spin)
    assert abs(surface_expected) == pytest.approx(2.5 * impulse, rel=1e-12)
    assert surface == pytest.approx(surface_expected, rel=IMPULSE_REL)
    assert _ln_e(r) == pytest.approx(_ln_e(r, "e_expected"), rel=LN_E_REL)


def test_fast_impact_with_ten_percent_overlap_keeps_e():
    # hard case: an SS impact fast enough to overlap by 10 % of the radius
    r = collide("SS", speed=0.65)
    assert r["max_overlap_ratio"] >= 0.10
    assert _ln_e(r) == pytest.approx(_ln_e(r, "e_expected"), rel=LN_E_REL)
    r = collide("SW", speed=0.66)
    assert r["max_overlap_ratio"] >= 0.10
    assert _ln_e(r) == pytest.approx(_ln_e(r, "e_expected"), rel=LN_E_REL)


@pytest.mark.parametrize("pair", ["SS", "SL", "LL", "SW", "LW"])
def test_impact_at_the_full_drums_fastest_speed_keeps_e_and_tc(pair):
    """Hard case of the paper's own drum (radius 9.6 cm): the fastest impact it allows, free fall
    across the diameter plus the wall speed (RunConfig.impact_speed, 2.24 m/s), overlaps by
    0.35-0.41 of the smaller radius. The law is linear, so e and t_c must stay as at 0.5 m/s:
    ln e within 3 % and t_c within 0.5 % at N_dt = 30, and the overlap within 2 % of the damped
    solution (module doc), below the derived bound max_overlap."""
    cfg = RunConfig()
    r = collide(pair, speed=cfg.impact_speed, config=cfg)
    assert 0.3 < r["max_overlap_ratio"] < cfg.max_overlap
    assert r["max_overlap_ratio"] == pytest.approx(r["max_overlap_expected"], rel=2e-2)
    assert _ln_e(r) == pytest.approx(_ln_e(r, "e_expected"), rel=LN_E_REL)
    assert r["contact_time"] == pytest.approx(r["contact_time_expected"], rel=5e-3)


@pytest.mark.parametrize("pair, tc_ms, e", [("SS", 1.195, 0.9635), ("LW", 2.391, 0.9284)])
def test_collide_cli_reports_notes_values(pair, tc_ms, e):
    out = subprocess.run([sys.executable, "-m", "bandsim.cli", "collide", "--pair", pair,
                          "--speed", "0.5", "--json"], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout)
    for key in ("e_measured", "e_expected", "contact_time", "contact_time_expected",
                "tangential_velocity", "tangential_velocity_expected", "spin_after", "spin_expected"):
        assert key in res
    # docs/model.md gives the unclipped law; clipping changes t_c by < 0.01 % and ln e by 0.75 % (SS)
    # and 1.5 % (LW), so ln e is held to 4 % of the NOTES value (a 10 % error in gamma fails it)
    assert res["contact_time"] * 1e3 == pytest.approx(tc_ms, rel=5e-3)
    assert math.log(res["e_measured"]) == pytest.approx(math.log(e), rel=4e-2)


def test_collide_rejects_bad_arguments():
    with pytest.raises(ValueError, match="pair"):
        collide("SX")
    with pytest.raises(ValueError, match="speed"):
        collide("SS", speed=-1)
    with pytest.raises(ValueError, match="wall impacts"):
        collide("SS", angle_deg=30)
