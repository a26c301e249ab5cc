"""Parameters: the paper's defaults, the derived pair constants of NOTES.md, and bad input."""

import math
import subprocess
import sys

import pytest

from bandsim.params import ConfigError, RunConfig, spring_dashpot

# NOTES.md, table "Linear spring-dashpot": Reff (mm), m_eff (kg), k, gamma, t_c (ms), e
NOTES = {
    "SS": (1.20, 1.737e-5, 120, 1.080e-3, 1.195, 0.9635),
    "SL": (1.60, 3.088e-5, 160, 1.920e-3, 1.380, 0.9580),
    "LL": (2.40, 1.390e-4, 240, 4.320e-3, 2.391, 0.9635),
    "SW": (2.40, 3.474e-5, 240, 4.320e-3, 1.196, 0.9284),
    "LW": (4.80, 2.779e-4, 480, 1.728e-2, 2.391, 0.9284),
}


def test_defaults_are_the_papers():
    c = RunConfig()
    assert (c.r_small, c.R_L, c.density) == (2.4e-3, 4.8e-3, 600.0)
    assert (c.r0, c.k0, c.gamma0, c.gamma_t) == (4e-3, 400.0, 0.012, 6.0)
    assert c.R_d == pytest.approx(40 * 2.4e-3)
    assert c.rotation_rate == 0.5 and c.dt_fraction == 30
    assert c.mu_SL == pytest.approx(0.5 * (c.mu_ss + c.mu_ll))
    # equal total volumes: N_S = 8 N_L
    assert c.n_small == pytest.approx(8 * c.n_large, rel=2e-3)


@pytest.mark.parametrize("pair", list(NOTES))
def test_pair_table_matches_notes(pair):
    reff, meff, k, g, tc, e = NOTES[pair]
    p = RunConfig().pair_table()[pair]
    assert p["reff"] * 1e3 == pytest.approx(reff, rel=1e-3)
    assert p["m_eff"] == pytest.approx(meff, rel=1e-3)
    assert p["k"] == pytest.approx(k, rel=1e-9)
    assert p["gamma"] == pytest.approx(g, rel=1e-9)
    assert p["t_c"] * 1e3 == pytest.approx(tc, rel=1e-3)
    assert p["e"] == pytest.approx(e, abs=1e-4)


def test_dt_is_shortest_collision_time_over_n_dt():
    c = RunConfig()
    assert c.dt == pytest.approx(1.195e-3 / 30, rel=1e-3)
    assert RunConfig(dt_fraction=60).dt == pytest.approx(c.dt / 2)


def test_clipped_solution_is_consistent():
    # clipping ends the push earlier: e_clipped > e, and both tend to 1 without damping
    s = spring_dashpot(120.0, 1.08e-3, 1.737e-5)
    assert s["e_clipped"] > s["e"]
    s0 = spring_dashpot(120.0, 0.0, 1.737e-5)
    assert s0["e_clipped"] == pytest.approx(1.0) and s0["t_c_clipped"] == pytest.approx(s0["t_c"])


@pytest.mark.parametrize(
    "data, words",
    [
        ({"drum_lenght": 0.4}, ["drum_lenght", "allowed keys"]),
        ({"drum_length": "long"}, ["drum_length", "'long'", "wrong type"]),
        ({"seed": 1.5}, ["seed", "integer"]),
        ({"r_small": -1e-3}, ["r_small", "-0.001", "> 0"]),
        ({"r_large": 2.0e-3}, ["r_large", "R_L > R_S"]),
        ({"fill_fraction": 0.6}, ["fill_fraction", "0.6", "<= 0.5"]),
        ({"fill_fraction": 0.05}, ["fill_fraction", ">= 0.1"]),
        ({"mu_ss": -0.1}, ["mu_ss", "-0.1", ">= 0"]),
        ({"drum_length": 0.01}, ["drum_length", "too short"]),
        ({"drum_radius": 0.01}, ["drum_radius", "too narrow"]),
        ({"dt_fraction": 3}, ["dt_fraction", "stability limit", "5"]),
        ({"threads": True}, ["threads", "wrong type"]),
        ({"n_grains": 10**7}, ["n_grains", "50 %"]),
        ({"gamma0": 5.0}, ["gamma0", "overdamps", "allowed: gamma0 <"]),
    ],
)
def test_bad_config_names_key_value_and_range(data, words):
    with pytest.raises(ConfigError) as err:
        RunConfig.from_dict(data)
    for w in words:
        assert w in str(err.value)


def test_missing_config_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        RunConfig.from_yaml(tmp_path / "nope.yaml")


@pytest.mark.parametrize("text", ["fill_fraction: 0.9\n", "foo: 1\n", "- a\n- b\n", "drum_length: [1\n"])
def test_cli_refuses_bad_config_with_status_2_and_no_output(tmp_path, text):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    out = tmp_path / "out.nc"
    r = subprocess.run([sys.executable, "-m", "bandsim.cli", "run", str(cfg), "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "error" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [cfg]
