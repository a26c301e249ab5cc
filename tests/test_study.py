"""bandsim.study without Snakemake: study validation and names, run expansion, ids, cells, estimates,
order, progress, tables and summary.md."""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from bandsim import study
from bandsim.params import PARAMETERS, RunConfig

REPO = Path(__file__).resolve().parents[1]


def product(**changes) -> dict:
    base = {"drum_lengths": [0.1, 0.2], "contrasts": [0.5, 1.0], "seeds": [1, 2],
            "run": {"mu_ll": 0.6, "drum_radius": 0.048, "revolutions": 3}}
    base.update(changes)
    return study.validate_study(base)


def test_run_ids_are_readable_and_stable():
    assert study.run_id(0.40, 0.5, 1) == "L40cm_c0.50_s1"
    assert study.run_id(0.10, 1.0, 2) == "L10cm_c1.00_s2"
    assert study.run_id(0.125, 0.333, 3) == "L12.5cm_c0.333_s3"
    assert study.run_id(1.6, 0.25, 0) == "L160cm_c0.25_s0"


def test_expand_is_the_full_product_with_defaults_and_contrast():
    runs = study.expand_runs(product())
    assert list(runs) == ["L10cm_c0.50_s1", "L10cm_c0.50_s2", "L10cm_c1.00_s1", "L10cm_c1.00_s2",
                          "L20cm_c0.50_s1", "L20cm_c0.50_s2", "L20cm_c1.00_s1", "L20cm_c1.00_s2"]
    run = runs["L20cm_c0.50_s2"]
    assert run.config["mu_ss"] == 0.3 and run.config["mu_ll"] == 0.6
    assert run.config["drum_length"] == 0.2 and run.config["seed"] == 2
    assert run.config["fill_fraction"] == RunConfig().fill_fraction  # engine default where absent
    assert not set(study.RUNTIME_KEYS) & set(run.config)
    assert set(run.config) == {f.name for f in dataclasses.fields(RunConfig)} - set(study.RUNTIME_KEYS)
    assert run.axes == {"drum_length": 0.2, "contrast": 0.5, "seed": 2}
    # without mu_ll in run:, the engine's mu_ll is used
    plain = study.expand_runs(study.validate_study({"drum_lengths": [0.2], "contrasts": [0.4], "seeds": [1]}))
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
def test_validate_study_names_the_key(changes, text):
    with pytest.raises(study.StudyError, match="invalid study config") as err:
        product(**changes)
    assert text in str(err.value)


@pytest.mark.parametrize("key", ["seed", "drum_length", "mu_ss"])
def test_keys_the_design_sets_are_refused_in_run(key):
    with pytest.raises(study.StudyError, match=rf"run\.{key} is set by the design"):
        study.expand_runs(product(run={key: 0.3 if key != "seed" else 4}))


def test_engine_limits_fail_per_run_with_the_key():
    with pytest.raises(study.StudyError, match=r"run L10cm_c0.50_s1 .*drum_radius = 0.005 is too narrow"):
        study.expand_runs(product(run={"drum_radius": 0.005}))
    with pytest.raises(study.StudyError, match="mu_ss"):
        study.expand_runs(product(contrasts=[9.0], run={"mu_ll": 2.0}))


def test_defaults_filled_from_the_schema():
    s = product()
    assert s["resources"] == study.RESOURCE_DEFAULTS


def test_estimate_follows_grains_times_steps():
    cfg = study.expand_runs(product())["L20cm_c1.00_s1"].config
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


def test_default_study_maps_lengths_and_contrasts_and_smoke_is_tiny():
    default = study.Study.from_file(REPO / "config" / "sweep.yaml")
    sw = default.config
    assert default.name == "default" and default.results == "results/default"
    assert len(sw["drum_lengths"]) >= 3 and len(sw["contrasts"]) >= 3 and len(sw["seeds"]) >= 2
    assert len(default.ids) >= 18
    assert 1.0 in sw["contrasts"] and min(sw["contrasts"]) < 1.0 < max(sw["contrasts"])  # mu_SS on both sides of mu_LL
    limits = {k: PARAMETERS[k].json_schema() for k in ("mu_ss", "mu_ll", "mu_sl")}
    for run in default.runs.values():
        c = run.run_config
        assert (c.resolved.drum_radius, c.fill_fraction) == (0.096, 0.2)  # the paper's radius and fill
        for key, value in (("mu_ss", c.mu_ss), ("mu_ll", c.mu_ll), ("mu_sl", c.resolved.mu_sl)):
            assert limits[key]["minimum"] <= value <= limits[key]["maximum"], (run.id, key, value)
    smoke = study.Study.from_file(REPO / "config" / "smoke.yaml")
    assert smoke.name == "smoke"
    grains = [smoke.estimate(r)["n_grains"] for r in smoke.ids]
    assert 200 <= min(grains) and max(grains) <= 600
    assert smoke.total_cost()["core_seconds"] < 120
    assert all(RunConfig.from_dict(r.config).revolutions <= 2 for r in smoke.runs.values())


@pytest.mark.parametrize("name", sorted(p.stem for p in (REPO / "config").glob("*.yaml")
                                        if "Expected cost" in p.read_text()))
def test_stated_costs_are_the_estimate(name):
    """A config's stated cost is bandsim.study's estimate, not typed by hand: after a change of
    the runs or of resources.throughput_per_thread, `snakemake -n --configfile FILE` prints the
    line to put in its place."""
    path = REPO / "config" / f"{name}.yaml"
    line = study.Study.from_file(path).cost_line(cores=2)
    assert f"#   {line}\n" in path.read_text(), f"{path.name}: state the cost as\n#   {line}"


def test_write_run_config_only_on_change(tmp_path):
    cfg = study.expand_runs(product())["L10cm_c0.50_s1"].config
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
    m = {"run_id": rid, "axes": {"drum_length": length, "contrast": contrast, "seed": seed},
         "drum_length": length, "contrast": contrast * 1.0000001, "seed": seed, "mu_ss": 0.3, "mu_ll": 0.6,
         "n_small": 100, "n_large": 12, "rotations": 2.0, "n_samples": 21, "n_slices": 10,
         "delta_seg": 0.5, "delta_seg_left": 0.4, "delta_seg_right": 0.6, "delta_seg_mixed": 0.1,
         "n_s_bands": 2, "n_l_bands": 1, "n_s_bands_paper": 0, "n_l_bands_paper": 1, "wall_bands": ["S", "S"],
         "band_min_width": 2, "analysis": {"last_fraction": 0.1},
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
    assert (df["contrast"] == [0.5, 0.5, 1.0, 1.0]).all()  # the design's value, not mu_ss/mu_ll
    assert (df["delta_seg_ratio"] == 5.0).all() and (df["n_grains"] == 112).all()
    assert (df["wall_band_left"] == "S").all() and (df["drum_length_cm"] == [10, 10, 20, 20]).all()
    out = {k: tmp_path / "summary" / k for k in ("o.csv", "o.png", "b.csv", "b.png", "c.csv", "c.png")}
    tables = study.write_phase_diagrams(tmp_path / "summary" / "runs.csv", out["o.csv"], out["o.png"],
                                        out["b.csv"], out["b.png"], out["c.csv"], out["c.png"])
    osc = pd.read_csv(out["o.csv"])
    assert len(osc) == 2 and (osc["n_oscillating"] == 1).all() and (osc["median_period_rotations"] == 4).all()
    assert (osc["over_threshold"] == 0.2).all() and (osc["measure"] == "strength").all()  # strength 3 / threshold 15
    bands = pd.read_csv(out["b.csv"])
    assert len(bands) == 2 and (bands["n_s_bands_by_seed"] == "s1:0, s2:0").all()  # paper's convention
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
    assert study.Study.from_config({}, root=tmp_path).ids == study.Study(study.validate_study(default)).ids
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
    with pytest.raises(study.StudyError, match="loop"):
        study.Study.from_config({"base": "a.yaml"}, root=tmp_path)
    _write(tmp_path / "b.yaml", {"base": None, "drum_lengths": [0.1], "contrasts": [1.0], "seeds": [3]})
    st = study.Study.from_config({"base": "a.yaml", "run": {"revolutions": 1}}, root=tmp_path)
    assert st.ids == ["L10cm_c1.00_s1"] and len(st.layers) == 2
    with pytest.raises(study.StudyError, match="does not exist"):
        study.Study.from_config({"base": "missing.yaml"}, root=tmp_path)


# ---- designs --------------------------------------------------------------------------------------
def test_grid_of_any_axes_with_derived_axes():
    st = study.Study(study.validate_study({
        "grid": {"mu_cap": [0.1, 1.0], "fill_fraction": [0.2, 0.35]}, "phase_axes": ["mu_cap", "fill_fraction"],
        "seeds": [1], "run": {"drum_radius": 0.048, "drum_length": 0.1, "revolutions": 2}}))
    assert st.ids == ["mu_cap0.10_fill_fraction0.20_s1", "mu_cap0.10_fill_fraction0.35_s1",
                      "mu_cap1.00_fill_fraction0.20_s1", "mu_cap1.00_fill_fraction0.35_s1"]
    run = st.runs["mu_cap1.00_fill_fraction0.35_s1"]
    assert (run.config["mu_cap_s"], run.config["mu_cap_l"], run.config["fill_fraction"]) == (1.0, 1.0, 0.35)
    assert run.axes == {"mu_cap": 1.0, "fill_fraction": 0.35, "seed": 1}
    assert st.phase_axes == ("mu_cap", "fill_fraction")
    # the product design is a grid over drum_length x contrast, with the same ids
    same = study.Study(study.validate_study({"grid": {"drum_length": [0.1], "contrast": [0.5]}, "seeds": [2],
                                             "run": {"mu_ll": 0.6}}))
    assert same.ids == ["L10cm_c0.50_s2"] and same.runs["L10cm_c0.50_s2"].config["mu_ss"] == 0.3


@pytest.mark.parametrize("data, text", [
    ({"grid": {"colour": [1]}, "seeds": [1]}, "grid.colour: unknown axis"),
    ({"grid": {"threads": [1, 2]}, "seeds": [1]}, "grid.threads: unknown axis"),
    ({"grid": {"mu_cap": [0.1], "mu_cap_s": [0.2]}, "seeds": [1]}, "both set mu_cap_s"),
    ({"grid": {"mu_cap": [0.1]}, "seeds": [1], "run": {"mu_cap_l": 0.3}}, "run.mu_cap_l is set by the design (grid.mu_cap)"),
    ({"grid": {"fill_fraction": [0.2, 0.3], "mu_ss": [0.3]}, "seeds": [1], "phase_axes": ["mu_ss", "drum_length"]},
     "phase_axes: 'drum_length' is not an axis"),
    ({"grid": {"fill_fraction": [0.2]}}, "seeds is missing"),
    ({"grid": {"friction_solver": ["explicit", "lammps"]}, "seeds": [1]}, "friction_solver"),
    ({"sweep": {"fill_fraction": [0.2]}, "seeds": [1]}, "sweep: (in the configuration) is now called grid:"),
    ({"runs": {"B": {"R_d": 0.1}}}, "runs.B.R_d: (in the configuration) key 'R_d' is not a parameter; the key is "
     "'drum_radius'"),
    ({"grid": {"mu_small_large": [0.3]}, "seeds": [1]}, "grid.mu_small_large: (in the configuration) key "
     "'mu_small_large' is not a parameter; the key is 'mu_sl'"),
    ({"runs": {"B": {}}, "run": {"skin_m": 1e-3}}, "run.skin_m: (in the configuration) key 'skin_m' is not a "
     "parameter; the key is 'skin'"),
    ({"runs": {"C": {"control": "B"}}}, "runs.C.control: 'B' is not another run"),
    ({"runs": {"C": {"control": "C"}}}, "runs.C.control: 'C' is not another run"),
    ({"name": "accuracy", "runs": {"B": {}}}, "name: 'accuracy' is reserved"),
    ({"name": "my study", "runs": {"B": {}}}, "name: 'my study' is not a folder name"),
    ({"drum_lengths": [0.1], "seeds": [1]}, "contrasts is missing"),
    ({"seeds": [1]}, "a study names one design"),
    ({"runs": {"B": {}}, "seeds": [1], "run": {"seed": 3}}, "runs.B: seed is set by seeds"),
    ({"runs": {"B": {"mu_ss": 20.0}}}, "runs.B.mu_ss: 20.0 is greater than the maximum"),
    ({"runs": {"B": {"drum_radius": 0.005}}}, "run B (run=B, seed=1): drum_radius = 0.005 is too narrow"),
    ({"runs": {"B b": {}}}, "does not match"),
])
def test_bad_designs_name_the_key(data, text):
    with pytest.raises(study.StudyError) as err:
        study.Study(study.validate_study(data))
    assert text in str(err.value)


def test_named_runs_with_their_own_keys_runtime_and_window():
    st = study.Study(study.validate_study({
        "runs": {"B": {"mu_ss": 0.6, "threads": 4, "max_overlap": 0.7},
                 "C": {"mu_ss": 0.3, "analysis_window": [10, None]}},
        "run": {"drum_length": 0.1, "revolutions": 40, "seed": 3}, "analysis": {"window": [5, 30]}}))
    assert st.ids == ["B", "C"] and st.design == "runs" and st.phase_axes is None
    b, c = st.runs["B"], st.runs["C"]
    assert b.config["mu_ss"] == 0.6 and c.config["mu_ss"] == 0.3 and b.seed == c.seed == 3
    assert b.threads == 4 and b.runtime == {"threads": 4, "max_overlap": 0.7, "checkpoint_every_rev": 4.0}
    assert "max_overlap" not in b.config and "threads" not in b.config
    assert b.analysis_window == (5, 30) and c.analysis_window == (10, None)
    seeded = study.Study(study.validate_study({"runs": {"B": {}}, "seeds": [1, 2]}))
    assert seeded.ids == ["B_s1", "B_s2"] and seeded.runs["B_s2"].seed == 2


def test_the_study_checkpoints_every_run_by_default():
    runs = study.expand_runs(product(run={"revolutions": 200, "drum_radius": 0.048}))
    assert all(r.runtime["checkpoint_every_rev"] == study.STUDY_CHECKPOINT_EVERY_REV for r in runs.values())
    short = study.expand_runs(product(run={"revolutions": 2, "drum_radius": 0.048, "checkpoint_every_rev": None}))
    assert all(r.runtime["checkpoint_every_rev"] == 0.2 for r in short.values())
    set_ = study.expand_runs(product(run={"checkpoint_every_rev": 1.5, "drum_radius": 0.048}))
    assert all(r.runtime["checkpoint_every_rev"] == 1.5 for r in set_.values())


def test_checkpoint_folder_follows_the_result_bits_only(tmp_path):
    cfg = study.expand_runs(product())["L10cm_c0.50_s1"].config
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
        assert (c.resolved.drum_radius, c.drum_length, c.fill_fraction, c.sample_every_rev) == (0.096, 0.4, 0.2, 0.1)
        assert c.revolutions >= 150 and {40.0, 75.0, 110.0} <= set(c.snapshot_revolutions)
        assert 12_500 <= c.n_small + c.n_large <= 13_500
    assert rep.runs["B"].seed == rep.runs["C"].seed
    walls = study.Study.from_file(REPO / "config" / "endwalls.yaml")
    caps = {(r.config["mu_cap_s"], r.config["fill_fraction"]) for r in walls.runs.values()}
    assert caps == {(m, f) for m in (0.1, 0.5, 1.0) for f in (0.2, 0.35)}
    assert all(r.run_config.resolved.drum_radius == 0.096 and 20 <= r.run_config.revolutions <= 30 for r in walls.runs.values())


def test_analysis_window_is_passed_to_the_analysis(monkeypatch):
    from bandsim import analysis

    seen = {}

    def analyze_dataset(ds, window=None):
        seen["window"] = window
        return {"delta_seg": 0.1}

    monkeypatch.setattr(analysis, "analyze_dataset", analyze_dataset)
    m = study.analyze_dataset(object(), window=[10, 75])
    assert seen["window"] == (10, 75) and m["analysis_window"] == [10, 75]
    # no configured window: the run's own before its merging
    monkeypatch.setattr(analysis, "pre_merging_window", lambda ds: (7.0, 47.0))
    m = study.analyze_dataset(object())
    assert seen["window"] == (7.0, 47.0) and m["analysis_window"] == [7.0, 47.0]
    assert m["analysis_window_source"] == "pre_merging"
    # an analysis without it: the analysis default
    monkeypatch.delattr(analysis, "pre_merging_window")
    m = study.analyze_dataset(object())
    assert seen["window"] is None and m["analysis_window"] is None and m["analysis_window_source"] == "default"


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
        m["axes"] = {"mu_cap": cap, "fill_fraction": fill, "seed": seed}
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
    assert cell.loc[(0.1, 0.2), "n_seeds"] == 2 and cell.loc[(1.0, 0.2), "n_oscillating"] == 1
    bands = pd.read_csv(out["b.csv"])
    assert list(bands.columns[:2]) == ["mu_cap", "fill_fraction"] and "drum_length" not in bands.columns
    caps = pd.read_csv(out["c.csv"]).set_index(["mu_cap", "fill_fraction"])
    a, b, c = caps.loc[(0.1, 0.2)], caps.loc[(1.0, 0.2)], caps.loc[(0.1, 0.35)]
    assert (a["n_caps_s"], a["n_caps_mixed"], a["cap_layer_majority"]) == (3, 1, "S")
    assert a["cap_s_share_mean"] == pytest.approx(0.7) and a["cap_s_share_bed"] == 0.5
    assert (b["n_caps_l"], b["cap_layer_majority"], c["n_caps_none"]) == (2, "L", 2) and pd.isna(c["cap_layer_majority"])
    for key in ("o.png", "b.png", "c.png"):
        assert out[key].stat().st_size > 0


# ---- names: one folder per study ------------------------------------------------------------------
def test_study_names_and_folders(tmp_path):
    """The name: the file's `name`, else the --configfile's stem; never the default study's
    inherited by a file layered on it."""
    _write(tmp_path / "config" / "sweep.yaml", {"base": None, "name": "default", "drum_lengths": [0.1],
                                                "contrasts": [1.0], "seeds": [1], "run": {"drum_radius": 0.048}})
    assert study.Study.from_config({}, root=tmp_path).name == "default"  # no --configfile: the default study
    layered = _write(tmp_path / "config" / "endwalls.yaml", {"seeds": [3]})
    st = study.Study.from_file(layered)
    assert st.name == "endwalls" and st.results == "results/endwalls" and st.ids == ["L10cm_c1.00_s3"]
    # Snakemake's --configfile list: the last file names the study, unless the overlay says `name`
    assert study.Study.from_config({"seeds": [3]}, root=tmp_path,
                                   configfiles=["a/first.yaml", "b/second.yaml"]).name == "second"
    assert study.Study.from_config({"seeds": [3], "name": "mine"}, root=tmp_path,
                                   configfiles=["second.yaml"]).name == "mine"
    with pytest.raises(study.StudyError, match="name: 'accuracy' is reserved"):
        study.Study.from_file(_write(tmp_path / "config" / "accuracy.yaml", {"seeds": [3]}))
    with pytest.raises(study.StudyError, match=r"sweep: \(in .*old.yaml\) is now called grid:"):
        study.Study.from_file(_write(tmp_path / "config" / "old.yaml", {"sweep": {"fill_fraction": [0.2]},
                                                                         "seeds": [1]}))
    # every shipped study file names a distinct folder
    names = [study.Study.from_file(p).name for p in sorted((REPO / "config").glob("*.yaml"))
             if not p.stem.startswith("accuracy")]
    assert len(names) == len(set(names)) and "default" in names and "accuracy" not in names


# ---- grid axes: the friction law and the time step --------------------------------------------------
def test_friction_solver_and_dt_fraction_are_grid_axes():
    st = study.Study(study.validate_study({
        "grid": {"friction_solver": ["explicit", "implicit"], "dt_fraction": [10, 30]}, "seeds": [1],
        "run": {"drum_radius": 0.048, "drum_length": 0.1, "revolutions": 2}}))
    assert st.ids == ["explicit_ndt10_s1", "explicit_ndt30_s1", "implicit_ndt10_s1", "implicit_ndt30_s1"]
    run = st.runs["explicit_ndt30_s1"]
    assert run.config["friction_solver"] == "explicit" and run.config["dt_fraction"] == 30
    assert run.run_config.dt == pytest.approx(run.run_config.collision_time / 30)
    assert st.phase_axes == ("friction_solver", "dt_fraction")
    # each changes results: they are in the checkpoint hash
    a, b = (RunConfig.from_dict(st.runs[r].config).config_hash() for r in ("explicit_ndt30_s1", "implicit_ndt30_s1"))
    assert a != b


# ---- cells, controls, order --------------------------------------------------------------------
def test_cells_and_equal_friction_controls():
    st = study.Study(product(contrasts=[0.5, 1.0, 1.5]))
    cells = st.cells()
    assert len(cells) == 6 and cells[(("drum_length", 0.1), ("contrast", 0.5))] == ["L10cm_c0.50_s1", "L10cm_c0.50_s2"]
    controls = st.controls()
    assert controls["L20cm_c1.50_s2"] == ["L20cm_c1.00_s1", "L20cm_c1.00_s2"]  # same length, contrast 1
    assert controls["L10cm_c1.00_s1"] == []  # a control has none
    named = study.Study(study.validate_study({"runs": {"B": {"mu_ss": 0.6}, "C": {"mu_ss": 0.3, "control": "B"}},
                                              "seeds": [2, 3], "run": {"drum_radius": 0.048, "drum_length": 0.1}}))
    assert named.controls() == {"B_s2": [], "B_s3": [], "C_s2": ["B_s2", "B_s3"], "C_s3": ["B_s2", "B_s3"]}
    assert named.runs["C_s2"].control == "B" and "control" not in named.runs["C_s2"].config


def test_longest_runs_first():
    st = study.Study(product(drum_lengths=[0.1, 0.2, 0.4]))
    order = st.longest_first()
    seconds = [st.estimate(r)["seconds"] for r in order]
    assert seconds == sorted(seconds, reverse=True) and order[0].startswith("L40cm")
    priorities = [st.priority(r) for r in order]
    assert priorities == sorted(priorities, reverse=True) and set(priorities) == {1, 2, 3}
    assert st.analysis_priority == 4
    # list scheduling: 4 jobs of 3, 3, 2, 2 s on 2 cores end at 5 s; a two-thread job takes both cores
    assert study.lpt_wall_seconds([(3, 1), (3, 1), (2, 1), (2, 1)], 2) == 5
    assert study.lpt_wall_seconds([(3, 2), (1, 1), (1, 1)], 2) == 4
    assert st.wall_seconds(1) == pytest.approx(sum(seconds))


# ---- the lead configs -----------------------------------------------------------------------------
def test_configs_for_the_long_runs():
    rep = study.Study.from_file(REPO / "config" / "reproduce.yaml")
    assert all(r.analysis_window is None for r in rep.runs.values())  # each run's own window
    assert rep.controls()["C"] == ["B"]
    explicit = study.Study.from_file(REPO / "config" / "reproduce_explicit.yaml")
    assert explicit.ids == ["B_explicit", "C_explicit"] and explicit.controls()["C_explicit"] == ["B_explicit"]
    for rid, same in (("B_explicit", "B"), ("C_explicit", "C")):
        c, ref = explicit.runs[rid].run_config, rep.runs[same].run_config
        assert (c.friction_solver, c.dt_fraction, c.revolutions, c.sample_every_rev, c.seed) == ("explicit", 30, 100, 0.1, 1)
        assert (c.mu_ss, c.mu_ll, c.resolved.mu_sl, c.mu_sw, c.mu_lw, c.resolved.drum_radius, c.drum_length, c.fill_fraction) == \
            (ref.mu_ss, ref.mu_ll, ref.resolved.mu_sl, ref.mu_sw, ref.mu_lw, ref.resolved.drum_radius, ref.drum_length, ref.fill_fraction)
        assert list(c.snapshot_revolutions) == list(range(0, 101, 5))
    seeds = study.Study.from_file(REPO / "config" / "reproduce_seeds.yaml")
    assert sorted(seeds.ids) == ["B_s2", "B_s3", "C_s2", "C_s3"]
    for rid, revs in (("C_s2", 80), ("C_s3", 80), ("B_s2", 60), ("B_s3", 60)):
        c = seeds.runs[rid].run_config
        assert (c.revolutions, c.friction_solver, c.dt_fraction) == (revs, "implicit", 10)
        assert list(c.snapshot_revolutions) == list(range(0, revs + 1, 5))
    assert seeds.longest_first()[:2] == ["C_s2", "C_s3"]
    sl = study.Study.from_file(REPO / "config" / "explicit_slice.yaml")
    laws = {(r.run_config.friction_solver, r.run_config.dt_fraction) for r in sl.runs.values()}
    assert laws == {("explicit", 30), ("explicit", 100), ("implicit", 10)}
    for r in sl.runs.values():
        c = r.run_config
        assert (c.resolved.drum_radius, c.drum_length, c.fill_fraction, c.revolutions, c.mu_ss, c.mu_ll) == (0.096, 0.1, 0.2, 40, 0.3, 0.6)
        assert 3200 <= sl.estimate(r.id)["n_grains"] <= 3300
    leads = study.Study.from_file(REPO / "config" / "leads.yaml")
    cfg = {rid: r.run_config for rid, r in leads.runs.items()}
    assert all((c.drum_length, c.resolved.drum_radius, c.revolutions, c.dt_fraction, c.friction_solver) == (0.2, 0.096, 30, 10, "implicit")
               for c in cfg.values())
    assert {c.rotation_rate for c in cfg.values()} == {0.25, 0.5, 1.0} and {c.fill_fraction for c in cfg.values()} == {0.2, 0.35}
    assert {round(c.mu_ss / c.mu_ll, 6) for c in cfg.values()} == {0.25, 0.5, 1.0, 2.0}
    for rid, controls in leads.controls().items():  # every contrast run has an equal-friction control of the same drum
        c = cfg[rid]
        if c.mu_ss != c.mu_ll:
            assert len(controls) == 1
            k = cfg[controls[0]]
            assert k.mu_ss == k.mu_ll == c.mu_ll and (k.rotation_rate, k.fill_fraction) == (c.rotation_rate, c.fill_fraction)


# ---- the analysis window of each run ----------------------------------------------------------
def test_unconfigured_window_is_the_runs_own_before_merging(monkeypatch):
    from bandsim import analysis

    seen = {}

    def analyze_dataset(ds, window=None):
        seen["w"] = window
        return {}

    monkeypatch.setattr(analysis, "analyze_dataset", analyze_dataset)
    monkeypatch.delattr(analysis, "pre_merging_window", raising=False)
    m = study.analyze_dataset(object())
    assert seen["w"] is None and m["analysis_window_source"] == "default"
    seen.clear()
    monkeypatch.setattr(analysis, "pre_merging_window", lambda ds: (6.0, 41.5), raising=False)
    m = study.analyze_dataset(object())
    assert seen["w"] == (6.0, 41.5) and m["analysis_window"] == [6.0, 41.5] and m["analysis_window_source"] == "pre_merging"
    seen.clear()
    m = study.analyze_dataset(object(), window=[10, 20])  # a configured window wins
    assert seen["w"] == (10, 20) and m["analysis_window_source"] == "config"


# ---- the study's tables: integer bands, a continuous oscillation measure, summary.md ------------
def _runs_frame():
    import pandas as pd

    rows = []
    for length, contrast, seed, n_l, n_s, strength in [
            (0.2, 0.5, 1, 3, 2, 14.0), (0.2, 0.5, 2, 2, 1, 18.0), (0.2, 1.0, 1, 2, 1, 3.0), (0.2, 1.0, 2, 2, 1, 2.0),
            (0.4, 0.5, 1, 3, 2, 5.0), (0.4, 0.5, 2, 3, 2, 6.0), (0.4, 1.0, 1, 3, 2, 2.0), (0.4, 1.0, 2, 2, 1, 2.5)]:
        rows.append(dict(run_id=study.run_id(length, contrast, seed), drum_length=length, contrast=contrast, seed=seed,
                         n_l_bands_paper=n_l, n_s_bands_paper=n_s, n_l_bands=n_l, n_s_bands=n_s + 2,
                         oscillation_strength=strength, oscillation_threshold=16.0,
                         oscillating=strength >= 16.0, oscillation_period_rotations=4.0 if strength >= 16 else None,
                         window_from_rev=5.6, window_to_rev=28.0 if seed == 1 else 20.0,
                         final_from_rev=25.2, final_to_rev=28.0, cap_layer_left="L", cap_layer_right="mixed",
                         cap_s_share_left=0.1, cap_s_share_right=0.4, cap_s_share_bed=0.5))
    return pd.DataFrame(rows)


def test_band_counts_stay_integers():
    table = study.band_count_table(_runs_frame()).set_index(["drum_length", "contrast"])
    cell = table.loc[(0.2, 0.5)]
    assert cell["n_l_bands_by_seed"] == "s1:3, s2:2" and cell["n_s_bands_by_seed"] == "s1:2, s2:1"
    assert (cell["n_l_bands_mode"], cell["n_l_bands_min"], cell["n_l_bands_max"]) == (2, 2, 3)  # a tie: the smaller
    assert table.loc[(0.4, 0.5), "n_s_bands_mode"] == 2 and table.attrs["convention"] == "paper"
    for col in [c for c in table.columns if c.endswith(("_mode", "_min", "_max")) and c.startswith("n_")]:
        assert (table[col] == table[col].round()).all(), col  # never a fractional median
    full = study.band_count_table(_runs_frame(), convention="full").set_index(["drum_length", "contrast"])
    assert full.loc[(0.2, 0.5), "n_s_bands_by_seed"] == "s1:4, s2:3"


def test_oscillation_measure_over_threshold_shows_a_near_miss():
    table = study.oscillation_table(_runs_frame()).set_index(["drum_length", "contrast"])
    near = table.loc[(0.2, 0.5)]
    assert near["over_threshold"] == pytest.approx((14 / 16 + 18 / 16) / 2) and near["above_threshold"]
    assert near["over_threshold_by_seed"] == "s1:0.88, s2:1.12" and near["n_oscillating"] == 1
    assert table.loc[(0.4, 1.0), "over_threshold"] == pytest.approx(2.25 / 16) and not table.loc[(0.4, 1.0), "above_threshold"]
    assert (table["window_from_rev_min"] == 5.6).all() and (table["window_to_rev_max"] == 28.0).all()
    assert study.summary.oscillation_window_text(table) == "window 5.6-20 to 5.6-28 rev (each run's own)"
    with pytest.raises(ValueError, match="allowed: strength, comparative"):
        study.oscillation_table(_runs_frame(), measure="peak")


def test_comparative_seeds_measure_is_a_named_choice(monkeypatch, tmp_path):
    """The older per-cell two-seed test stays as the measure "comparative_seeds": one comparison
    per contrast cell, its cell's runs against its control's, ratio over its threshold."""
    from bandsim.analysis import comparative, metrics

    df = _runs_frame()
    controls = study.Study(product(drum_lengths=[0.2, 0.4])).controls()
    files = {r: tmp_path / f"{r}.nc" for r in df["run_id"]}
    calls = []

    def compare(contrast_runs, control_runs):
        calls.append((contrast_runs, control_runs))
        return dict(ratio=30.0, threshold=10.0, significant=True, ci_low=20.0, ci_high=45.0, p_value=0.004)

    monkeypatch.setattr(comparative, "comparative_oscillation", compare)
    monkeypatch.setattr(metrics, "open_run", lambda path: str(path))
    table = study.oscillation_table(df, measure="comparative_seeds", controls=controls, run_files=files)
    cell = table.set_index(["drum_length", "contrast"]).loc[(0.2, 0.5)]
    assert cell["over_threshold"] == 3.0 and (cell["over_threshold_low"], cell["over_threshold_high"]) == (2.0, 4.5)
    assert cell["above_threshold"] and cell["called"] and cell["p_value"] == 0.004
    assert cell["measure"] == "comparative_seeds" and cell["ratio"] == 30.0
    assert calls[0] == ([str(files["L20cm_c0.50_s1"]), str(files["L20cm_c0.50_s2"])],
                        [str(files["L20cm_c1.00_s1"]), str(files["L20cm_c1.00_s2"])])
    control = table.set_index(["drum_length", "contrast"]).loc[(0.2, 1.0)]
    assert np.isnan(control["over_threshold"]) and not control["above_threshold"]  # no control of its own
    assert control["is_control"] and not cell["is_control"]
    assert len(calls) == 2  # one comparison per contrast cell
    with pytest.raises(ValueError, match="run_files lacks the runs"):
        study.oscillation_table(df, measure="comparative_seeds", controls=controls, run_files={})


def test_summary_md_has_one_row_per_cell(tmp_path):
    csv = tmp_path / "runs.csv"
    _runs_frame().to_csv(csv, index=False)
    text = study.write_summary_md(csv, tmp_path / "summary.md", ["drum_length", "contrast"], "demo")
    assert (tmp_path / "summary.md").read_text() == text
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith(("| l (cm)", "| ---"))]
    assert len(rows) == 4
    assert rows[0] == ("| 20 | 0.5 | 2 | s1: 3 L + 2 S; s2: 2 L + 1 S | s1: 0.88, s2: **1.12** | "
                       "s1:L/mixed, s2:L/mixed |")
    assert "paper's convention" in text and "final state: 25.2-28 rev" in text and "1 % threshold" in text


def test_summary_md_of_a_runs_design_has_one_row_per_run(tmp_path):
    """A runs design (config/reproduce.yaml and the like) has one cell per run, axis "run": a
    single string key, which pandas must not read as (rows, columns)."""
    df = _runs_frame().assign(run=lambda d: d["run_id"])
    csv = tmp_path / "runs.csv"
    df.to_csv(csv, index=False)
    text = study.write_summary_md(csv, tmp_path / "summary.md", ["run"], "demo")
    rows = [line for line in text.splitlines() if line.startswith("| L")]
    assert len(rows) == len(df)
    assert rows[0] == "| L20cm_c0.50_s1 | 1 | s1: 3 L + 2 S | s1: 0.88 | s1:L/mixed |"


# ---- progress ---------------------------------------------------------------------------------
def test_progress_counts_runs_and_scales_the_time_left(tmp_path):
    import datetime

    import xarray as xr

    st = study.Study(product(drum_lengths=[0.1, 0.2], contrasts=[1.0], seeds=[1]))
    results = tmp_path / st.results
    small, large = "L10cm_c1.00_s1", "L20cm_c1.00_s1"
    now = datetime.datetime(2030, 1, 1, 12, 0, tzinfo=datetime.timezone.utc)
    p = study.progress(st, tmp_path, cores=1, now=now)
    assert (p["done"], p["running"], p["speed_factor"]) == (0, 0, 1.0)
    assert p["seconds_left"] == pytest.approx(st.wall_seconds(1))
    # the small run is done and took twice its estimate; the large one has run for 10 s
    (results / "runs" / small).mkdir(parents=True)
    xr.Dataset(attrs={"wall_time_s": 2 * st.estimate(small)["seconds"]}).to_netcdf(results / "runs" / small / "cs.nc")
    log = results / "logs" / "simulate" / f"{large}.log"
    log.parent.mkdir(parents=True)
    log.write_text(f"started {(now - datetime.timedelta(seconds=10)).isoformat()}\nhost x\n")
    p = study.progress(st, tmp_path, cores=1, now=now)
    assert (p["done"], p["running"], p["speed_factor"]) == (1, 1, pytest.approx(2.0))
    assert p["seconds_left"] == pytest.approx(2 * st.estimate(large)["seconds"] - 10)
    line = study.progress_line(st, tmp_path, cores=1, now=now)
    assert line.startswith("study default: 1 of 2 simulations done, 1 running; about ") and "2.00 x" in line
    log.write_text(log.read_text() + "ended 2030-01-01T12:00:00+00:00, exit status 3\n")  # stopped: not running
    assert study.progress(st, tmp_path, cores=1, now=now)["running"] == 0
