"""Contact law, verified one impact at a time against analytical solutions (bandsim collide).

Expected values: the linear spring-dashpot clipped at zero (the engine's law; see
params.spring_dashpot) and, for oblique impacts, the impulse solution of the paper's friction law.
"""

import json
import subprocess
import sys

import pytest

from bandsim.collide import collide
from bandsim.params import RunConfig

PAIRS = ["SS", "SL", "LL", "SW", "LW"]


@pytest.mark.parametrize("pair", PAIRS)
def test_normal_impact_restitution_and_duration(pair):
    r = collide(pair, speed=0.5, dt_fraction=30)
    assert r["e_measured"] == pytest.approx(r["e_expected"], rel=5e-3)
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


@pytest.mark.parametrize("pair", ["SW", "LW"])
@pytest.mark.parametrize("mu, angle, spin, regime", OBLIQUE)
def test_oblique_wall_impact_against_impulse_solution(pair, mu, angle, spin, regime):
    cfg = RunConfig(mu_sw=mu, mu_lw=mu)
    r = collide(pair, speed=0.5, angle_deg=angle, spin=spin, config=cfg)
    assert r["regime"] == regime
    r_grain = cfg.r_small if pair == "SW" else cfg.R_L
    # within 1 % of the impact speed, in velocity and in surface speed R w
    assert r["tangential_velocity"] == pytest.approx(r["tangential_velocity_expected"], abs=5e-3)
    assert r_grain * r["spin_after"] == pytest.approx(r_grain * r["spin_expected"], abs=5e-3)
    assert r["e_measured"] == pytest.approx(r["e_expected"], rel=5e-3)


def test_fast_impact_with_ten_percent_overlap_keeps_e():
    # hard case: an SS impact fast enough to overlap by 10 % of the radius
    r = collide("SS", speed=0.65)
    assert r["max_overlap_ratio"] >= 0.10
    assert r["e_measured"] == pytest.approx(r["e_expected"], rel=2e-2)
    r = collide("SW", speed=0.66)
    assert r["max_overlap_ratio"] >= 0.10
    assert r["e_measured"] == pytest.approx(r["e_expected"], rel=2e-2)


@pytest.mark.parametrize("pair", ["SS", "SL", "LL", "SW", "LW"])
def test_impact_at_the_full_drums_fastest_speed_keeps_e_and_tc(pair):
    """Hard case of the paper's own drum (radius 9.6 cm): the fastest impact it allows, free fall
    across the diameter plus the wall speed (RunConfig.impact_speed, 2.24 m/s), overlaps by
    0.35-0.41 of the smaller radius. The law is linear, so e and t_c must stay as at 0.5 m/s:
    within 0.5 % at N_dt = 30, and the overlap within 2 % of the undamped estimate
    v sqrt(m_eff/k), below the derived bound max_overlap."""
    cfg = RunConfig()
    r = collide(pair, speed=cfg.impact_speed, config=cfg)
    assert 0.3 < r["max_overlap_ratio"] < cfg.max_overlap
    assert r["max_overlap_ratio"] == pytest.approx(r["max_overlap_expected"], rel=2e-2)
    assert r["e_measured"] == pytest.approx(r["e_expected"], rel=5e-3)
    assert r["contact_time"] == pytest.approx(r["contact_time_expected"], rel=5e-3)


@pytest.mark.parametrize("pair, tc_ms, e", [("SS", 1.195, 0.9635), ("LW", 2.391, 0.9284)])
def test_collide_cli_reports_notes_values(pair, tc_ms, e):
    out = subprocess.run([sys.executable, "-m", "bandsim.cli", "collide", "--pair", pair,
                          "--speed", "0.5", "--json"], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout)
    for key in ("e_measured", "e_expected", "contact_time", "contact_time_expected",
                "tangential_velocity", "tangential_velocity_expected", "spin_after", "spin_expected"):
        assert key in res
    # NOTES.md gives the unclipped law; clipping changes e by < 0.12 % and t_c by < 0.01 %
    assert res["contact_time"] * 1e3 == pytest.approx(tc_ms, rel=5e-3)
    assert res["e_measured"] == pytest.approx(e, rel=5e-3)


def test_collide_rejects_bad_arguments():
    with pytest.raises(ValueError, match="pair"):
        collide("SX")
    with pytest.raises(ValueError, match="speed"):
        collide("SS", speed=-1)
    with pytest.raises(ValueError, match="wall impacts"):
        collide("SS", angle_deg=30)
