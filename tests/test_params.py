"""Parameters: the paper's defaults, the derived pair constants of docs/model.md, and bad input."""

import math
import subprocess
import sys

import numpy as np
import pytest

from bandsim.params import ConfigError, RunConfig, spring_dashpot

# docs/model.md, table "Linear spring-dashpot": Reff (mm), m_eff (kg), k, gamma, t_c (ms), e
NOTES = {
    "SS": (1.20, 1.737e-5, 120, 1.080e-3, 1.195, 0.9635),
    "SL": (1.60, 3.088e-5, 160, 1.920e-3, 1.380, 0.9580),
    "LL": (2.40, 1.390e-4, 240, 4.320e-3, 2.391, 0.9635),
    "SW": (2.40, 3.474e-5, 240, 4.320e-3, 1.196, 0.9284),
    "LW": (4.80, 2.779e-4, 480, 1.728e-2, 2.391, 0.9284),
}


def test_defaults_are_the_papers():
    c = RunConfig()
    assert (c.r_small, c.resolved.r_large, c.density) == (2.4e-3, 4.8e-3, 600.0)
    assert (c.r0, c.k0, c.gamma0, c.gamma_t) == (4e-3, 400.0, 0.012, 6.0)
    assert c.resolved.drum_radius == pytest.approx(40 * 2.4e-3)
    assert c.rotation_rate == 0.5 and c.dt_fraction == 30
    assert c.resolved.mu_sl == pytest.approx(0.5 * (c.mu_ss + c.mu_ll))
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
        ({"rotation_rate": 0.0}, ["rotation_rate", "> 0"]),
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


# ---- the parameter table: one source for validation, schema, docs and the hash --------------------
def test_every_parameter_is_described_once():
    from dataclasses import fields

    from bandsim.params import PARAMETERS

    assert list(PARAMETERS) == [f.name for f in fields(RunConfig)]
    for p in PARAMETERS.values():
        assert p.doc and p.kind in ("float", "int", "bool", "choice", "floats"), p.name
        assert p.default == RunConfig().to_dict()[p.name], p.name
        if p.kind in ("float", "int", "floats"):
            assert p.lo is not None or p.hi is not None, f"{p.name} has no range"


def test_docs_parameter_table_is_generated_from_the_table():
    from pathlib import Path

    from bandsim.params import markdown_table

    doc = (Path(__file__).parents[1] / "docs" / "parameters.md").read_text()
    assert markdown_table() in doc, "docs/parameters.md is stale: regenerate with `bandsim params --format markdown`"


@pytest.mark.parametrize("name", sorted(__import__("bandsim.params", fromlist=["PARAMETERS"]).PARAMETERS))
def test_schema_and_validation_agree_at_every_bound(name):
    """The JSON schema of a key (generated) and RunConfig.from_dict accept and refuse the same
    values at its bounds: one range, not two."""
    from jsonschema import Draft202012Validator

    from bandsim.params import PARAMETERS

    p = PARAMETERS[name]
    check = Draft202012Validator(p.json_schema())
    if p.kind == "bool":
        cases = [(True, True), (False, True), (1, False)]
    elif p.kind == "choice":
        cases = [(c, True) for c in p.choices] + [("other", False)]
    else:
        cases = []
        for bound, inclusive, step in ((p.lo, p.lo_inc, -1), (p.hi, p.hi_inc, 1)):
            if bound is None:
                continue
            outside = bound + step * max(1.0, abs(bound)) * 1e-3 if p.kind != "int" else bound + step
            cases += [(outside, False)]
            if inclusive:
                cases += [(bound, True)]
        if p.kind == "floats":
            cases = [([v], ok) for v, ok in cases]
    for value, ok in cases:
        assert check.is_valid(value) == ok, (name, value)
        if not ok:
            with pytest.raises(ConfigError, match=name):
                RunConfig.from_dict({name: value})


def test_one_name_per_parameter_and_a_resolved_record():
    """Each parameter has one name: the key; its value in force is on cfg.resolved under the same
    name; the names once used for the resolved values are refused in a config, naming the key."""
    c = RunConfig(r_small=2e-3, slice_width=0.01)
    res = c.resolved
    assert (res.r_large, res.drum_radius, res.skin, res.slice_width) == (4e-3, pytest.approx(0.08),
                                                                       pytest.approx(0.8e-3), 0.01)
    assert (c.r_large, c.drum_radius, c.skin) == (None, None, None)  # the config as written
    assert res.n_grains == c.n_small + c.n_large and res.max_overlap == c.max_overlap
    assert set(res.to_dict()) == set(c.to_dict())
    for attr in ("R_L", "R_d", "skin_m", "slice_width_m", "mu_small_large", "mu_cap_small", "mu_cap_large"):
        assert not hasattr(c, attr)
    for old, new in (("R_L", "r_large"), ("R_d", "drum_radius"), ("skin_m", "skin"),
                     ("slice_width_m", "slice_width"), ("mu_small_large", "mu_sl")):
        with pytest.raises(ConfigError, match=f"key '{old}' is not a parameter; the key is '{new}'"):
            RunConfig.from_dict({old: 0.01})


def test_new_keys_resolve_and_validate():
    c = RunConfig(mu_sw=0.4, mu_lw=0.7)
    assert (c.resolved.mu_cap_s, c.resolved.mu_cap_l) == (0.4, 0.7)  # null -> the cylinder's values
    c = RunConfig.from_dict({"mu_cap_s": 0.1, "mu_cap_l": 1.0, "caps_rotate": False,
                             "friction_solver": "explicit",
                             "snapshot_revolutions": [0, 1, 2], "revolutions": 2})
    assert (c.resolved.mu_cap_s, c.resolved.mu_cap_l, c.caps_rotate, c.friction_solver) == (0.1, 1.0, False, "explicit")
    assert c.snapshot_revolutions == (0.0, 1.0, 2.0) and c.to_dict()["snapshot_revolutions"] == [0.0, 1.0, 2.0]
    r = c.resolved.to_dict()
    assert (r["mu_cap_s"], r["mu_cap_l"], r["caps_rotate"], r["friction_solver"]) == (0.1, 1.0, False, "explicit")
    assert r["max_overlap"] == c.max_overlap and c.to_dict()["max_overlap"] is None and c.max_overlap_derived
    for data, words in [
        ({"friction_solver": "lammps"}, ["friction_solver", "'lammps'", "'implicit', 'explicit'"]),
        ({"caps_rotate": "yes"}, ["caps_rotate", "true or false"]),
        ({"mu_cap_s": 12.0}, ["mu_cap_s", "<= 10"]),
        ({"max_overlap": 1.0}, ["max_overlap", "< 1"]),
        ({"snapshot_revolutions": [0.5, -1]}, ["snapshot_revolutions[1]", ">= 0"]),
        ({"snapshot_revolutions": [3.0]}, ["snapshot_revolutions[0]", "beyond the run's end", "revolutions = 2"]),
        ({"snapshot_revolutions": "40"}, ["snapshot_revolutions", "list of numbers"]),
    ]:
        with pytest.raises(ConfigError) as err:
            RunConfig.from_dict(data)
        for w in words:
            assert w in str(err.value), (data, str(err.value))


def test_mu_matrix_is_4x4_species_cylinder_caps():
    from bandsim.params import MU_CAPS, MU_CYLINDER

    c = RunConfig(mu_ss=0.3, mu_ll=0.6, mu_sw=0.5, mu_lw=0.4, mu_cap_s=0.1, mu_cap_l=0.9)
    m = c.mu_matrix()
    assert m.shape == (4, 4) and (m == m.T).all()
    assert (m[0, 0], m[1, 1], m[0, 1]) == (0.3, 0.6, pytest.approx(0.45))
    assert (m[0, MU_CYLINDER], m[1, MU_CYLINDER]) == (0.5, 0.4)
    assert (m[0, MU_CAPS], m[1, MU_CAPS]) == (0.1, 0.9)
    assert (m[2:, 2:] == 0).all()  # no wall-wall contacts


def test_derived_overlap_bound_of_the_papers_drum():
    """The overlap bound's worked numbers: v_imp = sqrt(4 g R_d) + 2 pi f R_d = 2.25 m/s in the paper's
    drum; the SL pair gives the largest overlap, 0.41 R_S; bound min(0.9, 1.5 x 0.41) = 0.62."""
    c = RunConfig()
    assert c.impact_speed == pytest.approx(2.2425, abs=1e-3)
    assert c.impact_overlap == pytest.approx(0.4105, abs=1e-3)
    assert c.max_overlap == pytest.approx(0.616, abs=1e-3) and c.max_overlap_derived
    # the SL value from the pair constants of docs/model.md: v sqrt(m_eff/k) / R_S
    meff, k = 3.088e-5, 160.0  # SL: m_eff (kg), k (N/m)
    assert c.impact_overlap == pytest.approx(2.2425 * (meff / k) ** 0.5 / 2.4e-3, rel=2e-3)
    assert RunConfig(max_overlap=0.3).max_overlap == 0.3 and not RunConfig(max_overlap=0.3).max_overlap_derived
    assert RunConfig(drum_radius=0.4).max_overlap == 0.9  # the ceiling
    assert RunConfig(drum_radius=0.048).max_overlap < c.max_overlap  # slower impacts
    # null is kept as written: a changed geometry derives the bound again
    assert c.replace(drum_radius=0.048).max_overlap == RunConfig(drum_radius=0.048).max_overlap
    assert RunConfig.from_dict(c.to_dict()) == c


# ---- keys that change no result bit: checked on whole runs --------------------------------------
# A tiny run (300 grains poured into a 4 cm slice of the paper's drum, then 0.05 revolution in 5
# sampling intervals; dt = t_c/10, some 3,300 steps in all) checkpointing every 0.02 rev: at
# samples 2 and 4, into a folder of its own.
TINY_RUN = dict(n_grains=300, drum_length=0.04, dt_fraction=10, revolutions=0.05, sample_every_rev=0.01,
                seed=2, checkpoint_every_rev=0.02)
UNREACHED_BOUND = 0.5  # of the smaller radius: below the derived 0.62, above the run's worst 0.16


def _tiny_run(tmp_path, name, **changes):
    """The tiny run with ``changes``: its Dataset, its config and its checkpoint folder."""
    import bandsim

    cfg = RunConfig.from_dict(dict(TINY_RUN, **changes))
    folder = tmp_path / name
    return bandsim.simulate(cfg, checkpoint_dir=folder), cfg, folder


def _sampled(ds):
    """Every sampled variable and coordinate of a run file, and the engine's counters."""
    out = {name: ds[name].values for name in list(ds.data_vars) + list(ds.coords)}
    out.update(steps=ds.attrs["steps"], worst_overlap=ds.attrs["worst_overlap"])
    return out


def _checkpoint(folder, config_hash):
    """The state in the newest checkpoint in folder; CheckpointError if it has another config hash."""
    from bandsim import checkpoint

    return checkpoint.state_of(checkpoint.load(folder, config_hash))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    return _tiny_run(tmp_path_factory.mktemp("tiny"), "base")


@pytest.mark.parametrize("change", [dict(threads=2), dict(max_overlap=UNREACHED_BOUND),
                                    dict(checkpoint_every_rev=0.01)], ids=lambda c: next(iter(c)))
def test_bit_neutral_key_changes_no_bit_of_a_run_and_not_its_checkpoint_hash(tiny_run, tmp_path, change):
    """Another thread count (2 against 1), another overlap bound (one the run does not reach) or
    another checkpoint cadence (every sample against every second one): every sampled variable
    has the same bits, the newest checkpoint the same config hash and the same state,
    and a checkpoint of the base run resumes under the changed config to the same bits."""
    import shutil

    import bandsim
    import numba

    from bandsim.params import BIT_NEUTRAL

    if change.get("threads", 1) > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("needs 2 Numba threads")
    base, base_cfg, base_folder = tiny_run
    assert base.attrs["worst_overlap"] < UNREACHED_BOUND < base_cfg.max_overlap
    assert set(change) <= BIT_NEUTRAL
    ds, cfg, folder = _tiny_run(tmp_path, "changed", **change)
    want, got = _sampled(base), _sampled(ds)
    assert want.keys() == got.keys()
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)
    assert cfg.config_hash() == base_cfg.config_hash()
    # the newest checkpoint (at sample 4 for either cadence) has the base's hash and state
    base_state = _checkpoint(base_folder, base_cfg.config_hash())
    changed_state = _checkpoint(folder, base_cfg.config_hash())
    assert changed_state.keys() == base_state.keys()
    for name in base_state:
        np.testing.assert_array_equal(changed_state[name], base_state[name], err_msg=name)
    # resume the base run's checkpoint under the changed config: accepted, and the same bits
    shutil.copytree(base_folder, tmp_path / "resumed")
    resumed = bandsim.simulate(cfg, checkpoint_dir=tmp_path / "resumed")
    assert resumed.attrs["resumed"] == 1
    for name, value in _sampled(resumed).items():
        np.testing.assert_array_equal(value, want[name], err_msg=name)


@pytest.mark.parametrize("change", [dict(seed=3), dict(mu_ss=0.4)], ids=lambda c: next(iter(c)))
def test_key_that_changes_bits_changes_the_run_and_the_checkpoint_hash(tiny_run, tmp_path, change):
    """The control of the test above, which shows that it can fail: another seed or another
    small-small friction coefficient changes the sampled variables, the config hash and the
    checkpoint's hash, and the base run's checkpoint is refused under the changed config."""
    import shutil

    import bandsim

    from bandsim.checkpoint import CheckpointError
    from bandsim.params import BIT_NEUTRAL

    base, base_cfg, base_folder = tiny_run
    assert not set(change) & BIT_NEUTRAL
    ds, cfg, folder = _tiny_run(tmp_path, "changed", **change)
    assert not np.array_equal(ds.kinetic_energy.values, base.kinetic_energy.values)
    assert cfg.config_hash() != base_cfg.config_hash()
    _checkpoint(folder, cfg.config_hash())
    with pytest.raises(CheckpointError, match="different configuration"):
        _checkpoint(folder, base_cfg.config_hash())
    shutil.copytree(base_folder, tmp_path / "resumed")
    with pytest.raises(CheckpointError, match="different configuration"):
        bandsim.simulate(cfg, checkpoint_dir=tmp_path / "resumed")


def test_keys_that_change_bits_are_in_the_hash():
    """Keys outside BIT_NEUTRAL (the geometry, the contact law, the filling, the seed) enter the
    hash: changing one changes it."""
    from bandsim.params import BIT_NEUTRAL, PARAMETERS

    base = RunConfig()
    other = dict(r_small=2.0e-3, r_large=4.0e-3, drum_radius=0.05, drum_length=0.2, seed=2,
                 mu_cap_s=0.2, caps_rotate=False, friction_solver="explicit", snapshot_revolutions=[1.0],
                 n_grains=1000, gravity=9.0, mu_ss=0.4, mu_sl=0.3, gamma0=0.01, k0=300.0)
    for key, value in other.items():
        assert key in PARAMETERS and key not in BIT_NEUTRAL, key
        assert base.replace(**{key: value}).config_hash() != base.config_hash(), key
    assert {"max_overlap", "checkpoint_every_rev", "threads"} <= BIT_NEUTRAL


def test_slices_and_cap_gap_bins():
    c = RunConfig()
    edges = c.slice_edges()
    assert edges[0] == 0 and edges[-1] == c.drum_length and len(edges) - 1 == round(0.4 / 9.6e-3)
    gaps = c.cap_gap_edges()
    assert len(gaps) - 1 == 16 and gaps[1] == pytest.approx(0.6e-3) and gaps[-1] == pytest.approx(2 * c.resolved.r_large)


def test_params_cli_prints_the_table_and_the_schema():
    out = subprocess.run([sys.executable, "-m", "bandsim.cli", "params", "--format", "schema"],
                         capture_output=True, text=True, check=True).stdout
    import json

    schema = json.loads(out)
    assert schema["properties"]["fill_fraction"]["maximum"] == 0.5
    assert schema["properties"]["rotation_rate"]["exclusiveMinimum"] == 0
