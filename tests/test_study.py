"""bandsim.study without Snakemake: sweep validation, run expansion, ids, estimates, tables."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import pytest
import yaml

from bandsim import study
from bandsim.params import RunConfig

REPO = Path(__file__).resolve().parents[1]


def sweep(**changes) -> dict:
    base = {"drum_lengths": [0.1, 0.2], "contrasts": [0.5, 1.0], "seeds": [1, 2],
            "run": {"mu_ll": 0.6, "drum_radius": 0.048, "revolutions": 3}}
    base.update(changes)
    return study.validate_sweep(base)


def test_run_ids_are_readable_and_stable():
    assert study.run_id(0.40, 0.5, 1) == "L40cm_c0.50_s1"
    assert study.run_id(0.10, 1.0, 2) == "L10cm_c1.00_s2"
    assert study.run_id(0.125, 0.333, 3) == "L12.5cm_c0.333_s3"
    assert study.run_id(1.6, 0.25, 0) == "L160cm_c0.25_s0"


def test_expand_is_the_full_product_with_defaults_and_contrast():
    runs = study.expand_runs(sweep())
    assert list(runs) == ["L10cm_c0.50_s1", "L10cm_c0.50_s2", "L10cm_c1.00_s1", "L10cm_c1.00_s2",
                          "L20cm_c0.50_s1", "L20cm_c0.50_s2", "L20cm_c1.00_s1", "L20cm_c1.00_s2"]
    run = runs["L20cm_c0.50_s2"]
    assert run.config["mu_ss"] == 0.3 and run.config["mu_ll"] == 0.6
    assert run.config["drum_length"] == 0.2 and run.config["seed"] == 2
    assert run.config["fill_fraction"] == RunConfig().fill_fraction  # engine default where absent
    assert not set(study.RUNTIME_KEYS) & set(run.config)
    assert set(run.config) == {f.name for f in dataclasses.fields(RunConfig)} - set(study.RUNTIME_KEYS)
    assert run.swept() == {"drum_length": 0.2, "contrast": 0.5, "seed": 2}
    # without mu_ll in run:, the engine's mu_ll is used
    plain = study.expand_runs(study.validate_sweep({"drum_lengths": [0.2], "contrasts": [0.4], "seeds": [1]}))
    assert plain["L20cm_c0.40_s1"].config["mu_ss"] == pytest.approx(0.4 * RunConfig().mu_ll)


def test_schema_run_keys_are_the_engine_keys():
    schema = study.schema()
    run_keys = set(schema["properties"]["run"]["properties"])
    assert run_keys == {f.name for f in dataclasses.fields(RunConfig)}
    assert set(schema["properties"]["resources"]["properties"]) == set(study.RESOURCE_DEFAULTS)
    for key, value in study.RESOURCE_DEFAULTS.items():
        assert schema["properties"]["resources"]["properties"][key]["default"] == value
    # the schema ships in the package (a non-editable install can validate a study; pyproject's
    # package-data names bandsim/schemas/*.yaml)
    import bandsim

    path = study.default_schema_path()
    assert path.is_file() and path.parent == Path(bandsim.__file__).parent / "schemas"


@pytest.mark.parametrize("changes, text", [
    ({"seeds": []}, "seeds: [] should be non-empty"),
    ({"contrasts": [-1.0]}, "contrasts[0]"),
    ({"bogus": 1}, "'bogus' was unexpected"),
    ({"run": {"fill_fraction": "lots"}}, "run.fill_fraction"),
    ({"run": {"gamma0": 5e6}}, "run.gamma0: 5000000.0 is greater than the maximum"),
])
def test_validate_sweep_names_the_key(changes, text):
    with pytest.raises(study.SweepError, match="invalid sweep config") as err:
        sweep(**changes)
    assert text in str(err.value)


@pytest.mark.parametrize("key", ["seed", "drum_length", "mu_ss"])
def test_keys_the_sweep_sets_are_refused_in_run(key):
    with pytest.raises(study.SweepError, match=rf"run\.{key} is set by the sweep"):
        study.expand_runs(sweep(run={key: 0.3 if key != "seed" else 4}))


def test_engine_limits_fail_per_run_with_the_key():
    with pytest.raises(study.SweepError, match=r"run L10cm_c0.50_s1 .*drum_radius = 0.005 is too narrow"):
        study.expand_runs(sweep(run={"drum_radius": 0.005}))
    with pytest.raises(study.SweepError, match="mu_ss"):
        study.expand_runs(sweep(contrasts=[9.0], run={"mu_ll": 2.0}))


def test_defaults_filled_from_the_schema():
    s = sweep()
    assert s["resources"] == study.RESOURCE_DEFAULTS


def test_estimate_follows_grains_times_steps():
    cfg = study.expand_runs(sweep())["L20cm_c1.00_s1"].config
    res = dict(study.RESOURCE_DEFAULTS, min_runtime_min=1)
    one = study.estimate_resources(cfg, 1, res)
    rc = RunConfig.from_dict(cfg)
    assert one["n_grains"] == rc.n_small + rc.n_large
    assert one["steps"] == math.ceil(rc.revolutions / rc.rotation_rate / rc.dt)
    assert one["particle_steps"] == one["n_grains"] * (one["steps"] + math.ceil(2.0 / rc.dt))
    assert one["seconds"] == pytest.approx(one["particle_steps"] / 6e6)
    assert one["runtime_min"] == max(1, math.ceil(2.0 * one["seconds"] / 60))
    two = study.estimate_resources(cfg, 2, res)
    assert two["seconds"] == pytest.approx(one["seconds"] / 2)
    longer = study.estimate_resources({**cfg, "revolutions": 30}, 1, res)
    assert longer["runtime_min"] > one["runtime_min"]
    assert study.estimate_resources(cfg, 1)["runtime_min"] >= study.RESOURCE_DEFAULTS["min_runtime_min"]
    assert 1000 < one["mem_mb"] < 1100


def test_default_study_fits_the_budget_and_smoke_is_tiny():
    default = study.Study.from_file(REPO / "config" / "sweep.yaml")
    sw = default.sweep
    assert len(sw["drum_lengths"]) >= 2 and len(sw["seeds"]) >= 2 and 1.0 in sw["contrasts"]
    cost = default.total_cost()
    # two cores, 60 minutes: at the throughput measured with two runs side by side, the
    # simulations leave at least 5 minutes for compilation, filling and analysis (the measured
    # wall time of the whole study is in the README)
    assert cost["core_seconds"] / 2 < 3600 - 300, cost
    smoke = study.Study.from_file(REPO / "config" / "smoke.yaml")
    grains = [smoke.estimate(r)["n_grains"] for r in smoke.ids]
    assert 200 <= min(grains) and max(grains) <= 600
    assert smoke.total_cost()["core_seconds"] < 120
    assert all(RunConfig.from_dict(r.config).revolutions <= 2 for r in smoke.runs.values())


def test_write_run_config_only_on_change(tmp_path):
    cfg = study.expand_runs(sweep())["L10cm_c0.50_s1"].config
    path = tmp_path / "run" / "config.yaml"
    assert study.write_run_config(cfg, path)
    os.utime(path, (1_000_000, 1_000_000))
    assert not study.write_run_config(cfg, path)
    assert path.stat().st_mtime == 1_000_000
    runtime_defaults = {k: RunConfig().to_dict()[k] for k in study.RUNTIME_KEYS}
    assert RunConfig.from_yaml(path).to_dict() == {**cfg, **runtime_defaults}
    assert study.write_run_config({**cfg, "mu_sw": 0.4}, path)
    assert path.stat().st_mtime != 1_000_000


def test_job_threads_follow_slurm(monkeypatch):
    monkeypatch.delenv("SLURM_CPUS_PER_TASK", raising=False)
    assert study.job_threads(3) == 3
    monkeypatch.setenv("SLURM_CPUS_PER_TASK", "8")
    assert study.job_threads(1) == 8
    monkeypatch.setenv("SLURM_CPUS_PER_TASK", "x")
    with pytest.raises(ValueError, match="SLURM_CPUS_PER_TASK"):
        study.job_threads(1)


def _metrics(rid, length, contrast, seed, **extra):
    m = {"run_id": rid, "sweep": {"drum_length": length, "contrast": contrast, "seed": seed},
         "drum_length": length, "contrast": contrast * 1.0000001, "seed": seed, "mu_ss": 0.3, "mu_ll": 0.6,
         "n_small": 100, "n_large": 12, "rotations": 2.0, "n_samples": 21, "n_slices": 10,
         "delta_seg": 0.5, "delta_seg_left": 0.4, "delta_seg_right": 0.6, "delta_seg_mixed": 0.1,
         "n_s_bands": 2, "n_l_bands": 1, "wall_bands": ["S", "S"], "band_min_width": 2,
         "oscillating": False, "oscillation_period_rotations": None, "oscillation_strength": 3.0,
         "oscillation_threshold": 15.0, "radial_segregation": 0.1, "rotation_rate": 0.5, "dt": 6e-5,
         "steps": 1000, "threads": 1, "wall_time_s": 12.0, "particle_steps_per_s": 5e6}
    m.update(extra)
    return m


def test_runs_table_and_phase_diagrams(tmp_path):
    import matplotlib.image as mpimg
    import pandas as pd

    paths = []
    for i, (length, contrast, seed) in enumerate([(0.2, 1.0, 2), (0.1, 0.5, 1), (0.2, 1.0, 1), (0.1, 0.5, 2)]):
        p = tmp_path / f"m{i}.json"
        p.write_text(json.dumps(_metrics(study.run_id(length, contrast, seed), length, contrast, seed,
                                         oscillating=bool(seed == 1), oscillation_period_rotations=4.0 if seed == 1 else None)))
        paths.append(p)
    df = study.write_runs_csv(paths, tmp_path / "summary" / "runs.csv")
    assert list(df.columns) == study.RUNS_COLUMNS
    assert list(df["run_id"]) == ["L10cm_c0.50_s1", "L10cm_c0.50_s2", "L20cm_c1.00_s1", "L20cm_c1.00_s2"]
    assert (df["contrast"] == [0.5, 0.5, 1.0, 1.0]).all()  # the swept value, not mu_ss/mu_ll
    assert (df["delta_seg_ratio"] == 5.0).all() and (df["n_grains"] == 112).all()
    assert (df["wall_band_left"] == "S").all() and (df["drum_length_cm"] == [10, 10, 20, 20]).all()
    out = {k: tmp_path / "summary" / k for k in ("o.csv", "o.png", "b.csv", "b.png", "c.csv", "c.png")}
    tables = study.write_phase_diagrams(tmp_path / "summary" / "runs.csv", out["o.csv"], out["o.png"],
                                        out["b.csv"], out["b.png"], out["c.csv"], out["c.png"])
    osc = pd.read_csv(out["o.csv"])
    assert len(osc) == 2 and (osc["fraction_oscillating"] == 0.5).all() and (osc["median_period_rotations"] == 4).all()
    assert len(tables["phase_bands"]) == 2
    caps = pd.read_csv(out["c.csv"])  # these runs have no cap calls: every cap "not called"
    assert list(caps.columns[:4]) == ["drum_length", "contrast", "n_seeds", "n_runs"] and (caps["n_caps_none"] == 4).all()
    for key in ("o.png", "b.png", "c.png"):
        assert mpimg.imread(out[key]).ndim == 3
    assert sorted(p.name for p in out["o.csv"].parent.iterdir()) == sorted(list(out) + ["runs.csv"])  # no temporaries


def test_failed_simulation_leaves_no_file(tmp_path):
    cfg = dict(study.WARM_CONFIG, settle_max_time=0.01)  # cannot settle in 10 ms: exit status 4
    config = tmp_path / "config.yaml"
    study.write_run_config(cfg, config)
    out = tmp_path / "cs.nc"
    stale = out.with_name("cs.nc.checkpoint-000000000000")
    stale.mkdir()
    assert study.run_simulation(config, out) == 4
    assert not out.exists() and not list(tmp_path.glob("*.nc")) and not list(tmp_path.glob(".cs.nc*"))
    assert not stale.exists()  # checkpoints of another configuration are removed


# ---- layering: a partial configuration on the default study --------------------------------------
def _write(path, data):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data))
    return path


def test_partial_configuration_is_layered_on_the_default_study(tmp_path):
    default = {"base": None, "drum_lengths": [0.1, 0.2], "contrasts": [0.5, 1.0], "seeds": [1, 2],
               "run": {"drum_radius": 0.048, "mu_ll": 0.6, "revolutions": 50},
               "resources": {"safety_factor": 3.0}}
    _write(tmp_path / "config" / "sweep.yaml", default)
    st = study.Study.from_config({"seeds": [5], "run": {"revolutions": 2}}, root=tmp_path)
    assert st.ids == ["L10cm_c0.50_s5", "L10cm_c1.00_s5", "L20cm_c0.50_s5", "L20cm_c1.00_s5"]
    cfg = st.runs["L10cm_c0.50_s5"].config
    assert cfg["drum_radius"] == 0.048 and cfg["revolutions"] == 2 and cfg["mu_ss"] == 0.3  # run: merged key by key
    assert st.resources["safety_factor"] == 3.0 and st.layers == [(tmp_path / "config" / "sweep.yaml").resolve()]
    # nothing given: the default study itself
    assert study.Study.from_config({}, root=tmp_path).ids == study.Study(study.validate_sweep(default)).ids
    # base: null stands alone: the engine's defaults, not the default study's
    alone = study.Study.from_config({"base": None, "drum_lengths": [0.4], "contrasts": [1.0], "seeds": [1]},
                                    root=tmp_path)
    assert alone.runs["L40cm_c1.00_s1"].config["drum_radius"] is None and alone.layers == []


def test_another_design_replaces_the_base_design_whole(tmp_path):
    _write(tmp_path / "config" / "sweep.yaml", {"drum_lengths": [0.1], "contrasts": [0.5], "seeds": [1, 2],
                                                "run": {"drum_radius": 0.048}})
    st = study.Study.from_config({"runs": {"B": {"mu_ss": 0.6, "mu_ll": 0.6}}}, root=tmp_path)
    assert st.design == "runs" and st.ids == ["B"]  # no drum_lengths, contrasts or seeds inherited
    assert st.runs["B"].config["drum_radius"] == 0.048  # run: still layered


def test_base_files_chain_and_loops_are_refused(tmp_path):
    _write(tmp_path / "a.yaml", {"base": "b.yaml", "seeds": [1]})
    _write(tmp_path / "b.yaml", {"base": "a.yaml", "drum_lengths": [0.1], "contrasts": [1.0]})
    with pytest.raises(study.SweepError, match="loop"):
        study.Study.from_config({"base": "a.yaml"}, root=tmp_path)
    _write(tmp_path / "b.yaml", {"base": None, "drum_lengths": [0.1], "contrasts": [1.0], "seeds": [3]})
    st = study.Study.from_config({"base": "a.yaml", "run": {"revolutions": 1}}, root=tmp_path)
    assert st.ids == ["L10cm_c1.00_s1"] and len(st.layers) == 2
    with pytest.raises(study.SweepError, match="does not exist"):
        study.Study.from_config({"base": "missing.yaml"}, root=tmp_path)


# ---- designs --------------------------------------------------------------------------------------
def test_sweep_of_any_axes_with_derived_axes():
    st = study.Study(study.validate_sweep({
        "sweep": {"mu_cap": [0.1, 1.0], "fill_fraction": [0.2, 0.35]}, "phase_axes": ["mu_cap", "fill_fraction"],
        "seeds": [1], "run": {"drum_radius": 0.048, "drum_length": 0.1, "revolutions": 2}}))
    assert st.ids == ["mu_cap0.10_fill_fraction0.20_s1", "mu_cap0.10_fill_fraction0.35_s1",
                      "mu_cap1.00_fill_fraction0.20_s1", "mu_cap1.00_fill_fraction0.35_s1"]
    run = st.runs["mu_cap1.00_fill_fraction0.35_s1"]
    assert (run.config["mu_cap_s"], run.config["mu_cap_l"], run.config["fill_fraction"]) == (1.0, 1.0, 0.35)
    assert run.swept() == {"mu_cap": 1.0, "fill_fraction": 0.35, "seed": 1}
    assert st.phase_axes == ("mu_cap", "fill_fraction")
    # the product design is a sweep over drum_length x contrast, with the same ids
    same = study.Study(study.validate_sweep({"sweep": {"drum_length": [0.1], "contrast": [0.5]}, "seeds": [2],
                                             "run": {"mu_ll": 0.6}}))
    assert same.ids == ["L10cm_c0.50_s2"] and same.runs["L10cm_c0.50_s2"].config["mu_ss"] == 0.3


@pytest.mark.parametrize("data, text", [
    ({"sweep": {"colour": [1]}, "seeds": [1]}, "sweep.colour: unknown axis"),
    ({"sweep": {"threads": [1, 2]}, "seeds": [1]}, "sweep.threads: unknown axis"),
    ({"sweep": {"mu_cap": [0.1], "mu_cap_s": [0.2]}, "seeds": [1]}, "both set mu_cap_s"),
    ({"sweep": {"mu_cap": [0.1]}, "seeds": [1], "run": {"mu_cap_l": 0.3}}, "run.mu_cap_l is set by the sweep (sweep.mu_cap)"),
    ({"sweep": {"fill_fraction": [0.2, 0.3], "mu_ss": [0.3]}, "seeds": [1], "phase_axes": ["mu_ss", "drum_length"]},
     "phase_axes: 'drum_length' is not an axis"),
    ({"sweep": {"fill_fraction": [0.2]}}, "seeds is missing"),
    ({"drum_lengths": [0.1], "seeds": [1]}, "contrasts is missing"),
    ({"seeds": [1]}, "a study names one design"),
    ({"runs": {"B": {}}, "seeds": [1], "run": {"seed": 3}}, "runs.B: seed is set by seeds"),
    ({"runs": {"B": {"mu_ss": 20.0}}}, "runs.B.mu_ss: 20.0 is greater than the maximum"),
    ({"runs": {"B": {"drum_radius": 0.005}}}, "run B (run=B, seed=1): drum_radius = 0.005 is too narrow"),
    ({"runs": {"B b": {}}}, "does not match"),
])
def test_bad_designs_name_the_key(data, text):
    with pytest.raises(study.SweepError) as err:
        study.Study(study.validate_sweep(data))
    assert text in str(err.value)


def test_named_runs_with_their_own_keys_runtime_and_window():
    st = study.Study(study.validate_sweep({
        "runs": {"B": {"mu_ss": 0.6, "threads": 4, "max_overlap": 0.7},
                 "C": {"mu_ss": 0.3, "analysis_window": [10, None]}},
        "run": {"drum_length": 0.1, "revolutions": 40, "seed": 3}, "analysis": {"window": [5, 30]}}))
    assert st.ids == ["B", "C"] and st.design == "runs" and st.phase_axes is None
    b, c = st.runs["B"], st.runs["C"]
    assert b.config["mu_ss"] == 0.6 and c.config["mu_ss"] == 0.3 and b.seed == c.seed == 3
    assert b.threads == 4 and b.runtime == {"threads": 4, "max_overlap": 0.7, "checkpoint_every_rev": 4.0}
    assert "max_overlap" not in b.config and "threads" not in b.config
    assert b.analysis_window == (5, 30) and c.analysis_window == (10, None)
    seeded = study.Study(study.validate_sweep({"runs": {"B": {}}, "seeds": [1, 2]}))
    assert seeded.ids == ["B_s1", "B_s2"] and seeded.runs["B_s2"].seed == 2


def test_the_study_checkpoints_every_run_by_default():
    runs = study.expand_runs(sweep(run={"revolutions": 200, "drum_radius": 0.048}))
    assert all(r.runtime["checkpoint_every_rev"] == study.STUDY_CHECKPOINT_EVERY_REV for r in runs.values())
    short = study.expand_runs(sweep(run={"revolutions": 2, "drum_radius": 0.048, "checkpoint_every_rev": None}))
    assert all(r.runtime["checkpoint_every_rev"] == 0.2 for r in short.values())
    set_ = study.expand_runs(sweep(run={"checkpoint_every_rev": 1.5, "drum_radius": 0.048}))
    assert all(r.runtime["checkpoint_every_rev"] == 1.5 for r in set_.values())


def test_checkpoint_folder_follows_the_result_bits_only(tmp_path):
    cfg = study.expand_runs(sweep())["L10cm_c0.50_s1"].config
    out = tmp_path / "cs.nc"
    base = study.checkpoint_dir_for(cfg, out)
    assert study.checkpoint_dir_for(cfg, out, {"max_overlap": 0.8, "checkpoint_every_rev": 2.0}) == base
    assert study.checkpoint_dir_for({**cfg, "mu_sw": 0.4}, out) != base
    assert study.checkpoint_dir_for(cfg, out, {"threads": 2}) == base


def test_paper_reproduce_and_endwall_configs():
    rep = study.Study.from_file(REPO / "config" / "reproduce.yaml")
    assert rep.ids == ["B", "C"]
    for rid in rep.ids:
        c = rep.runs[rid].run_config
        assert (c.R_d, c.drum_length, c.fill_fraction, c.sample_every_rev) == (0.096, 0.4, 0.2, 0.1)
        assert c.revolutions >= 150 and {40.0, 75.0, 110.0} <= set(c.snapshot_revolutions)
        assert 12_500 <= c.n_small + c.n_large <= 13_500
    assert rep.runs["B"].seed == rep.runs["C"].seed
    walls = study.Study.from_file(REPO / "config" / "endwalls.yaml")
    caps = {(r.config["mu_cap_s"], r.config["fill_fraction"]) for r in walls.runs.values()}
    assert caps == {(m, f) for m in (0.1, 0.5, 1.0) for f in (0.2, 0.35)}
    assert all(r.run_config.R_d == 0.096 and 20 <= r.run_config.revolutions <= 30 for r in walls.runs.values())


def test_analysis_window_is_passed_to_the_analysis(monkeypatch):
    from bandsim import analysis

    seen = {}

    def analyze_dataset(ds, window=None):
        seen["window"] = window
        return {"delta_seg": 0.1}

    monkeypatch.setattr(analysis, "analyze_dataset", analyze_dataset)
    m = study.analyze_dataset(object(), window=[10, 75])
    assert seen["window"] == (10, 75) and m["analysis_window"] == [10, 75]
    m = study.analyze_dataset(object())
    assert seen["window"] is None and m["analysis_window"] is None


def test_summary_warns_when_engines_are_mixed(tmp_path, capsys):
    paths = []
    for i, digest in enumerate(["aa" * 32, "aa" * 32, "bb" * 32]):
        p = tmp_path / f"m{i}.json"
        p.write_text(json.dumps(_metrics(study.run_id(0.1, 1.0, i), 0.1, 1.0, i, engine_digest=digest)))
        paths.append(p)
    df = study.write_runs_csv(paths[:2], tmp_path / "one.csv")
    assert "engine_digest" in df.columns and "different engines" not in capsys.readouterr().err
    study.write_runs_csv(paths, tmp_path / "two.csv")
    err = capsys.readouterr().err
    assert "2 different engines" in err and "L10cm_c1.00_s2" in err


def test_phase_diagrams_over_other_axes(tmp_path):
    import pandas as pd

    paths = []
    calls = [("S", "S"), ("S", "mixed"), ("L", "L"), (None, None)]
    for i, (cap, fill, seed) in enumerate([(0.1, 0.2, 1), (0.1, 0.2, 2), (1.0, 0.2, 1), (0.1, 0.35, 1)]):
        m = _metrics(f"r{i}", 0.1, 1.0, seed, oscillating=bool(cap > 0.5), cap_layer_left=calls[i][0],
                     cap_layer_right=calls[i][1], cap_s_share_left=0.8 if calls[i][0] else None,
                     cap_s_share_right=0.6 if calls[i][1] else None, cap_s_share_bed=0.5)
        m["sweep"] = {"mu_cap": cap, "fill_fraction": fill, "seed": seed}
        p = tmp_path / f"m{i}.json"
        p.write_text(json.dumps(m))
        paths.append(p)
    df = study.write_runs_csv(paths, tmp_path / "runs.csv")
    assert list(df.columns[-2:]) == ["mu_cap", "fill_fraction"]
    assert (df["cap_s_share_bed"] == 0.5).all() and list(df["cap_layer_left"].fillna("-")) == ["S", "S", "-", "L"]
    out = {k: tmp_path / k for k in ("o.csv", "o.png", "b.csv", "b.png", "c.csv", "c.png")}
    study.write_phase_diagrams(tmp_path / "runs.csv", out["o.csv"], out["o.png"], out["b.csv"], out["b.png"],
                               out["c.csv"], out["c.png"], axes=("mu_cap", "fill_fraction"))
    osc = pd.read_csv(out["o.csv"])
    assert list(osc.columns[:2]) == ["mu_cap", "fill_fraction"] and len(osc) == 3
    cell = osc.set_index(["mu_cap", "fill_fraction"])
    assert cell.loc[(0.1, 0.2), "n_seeds"] == 2 and cell.loc[(1.0, 0.2), "fraction_oscillating"] == 1.0
    bands = pd.read_csv(out["b.csv"])
    assert list(bands.columns[:2]) == ["mu_cap", "fill_fraction"] and "drum_length" not in bands.columns
    caps = pd.read_csv(out["c.csv"]).set_index(["mu_cap", "fill_fraction"])
    a, b, c = caps.loc[(0.1, 0.2)], caps.loc[(1.0, 0.2)], caps.loc[(0.1, 0.35)]
    assert (a["n_caps_s"], a["n_caps_mixed"], a["cap_layer_majority"]) == (3, 1, "S")
    assert a["cap_s_share_mean"] == pytest.approx(0.7) and a["cap_s_share_bed"] == 0.5
    assert (b["n_caps_l"], b["cap_layer_majority"], c["n_caps_none"]) == (2, "L", 2) and pd.isna(c["cap_layer_majority"])
    for key in ("o.png", "b.png", "c.png"):
        assert out[key].stat().st_size > 0
