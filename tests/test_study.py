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
SCHEMA = REPO / "workflow" / "schemas" / "sweep.schema.yaml"


def sweep(**changes) -> dict:
    base = {"drum_lengths": [0.1, 0.2], "contrasts": [0.5, 1.0], "seeds": [1, 2],
            "run": {"mu_ll": 0.6, "drum_radius": 0.048, "revolutions": 3}}
    base.update(changes)
    return study.validate_sweep(base, SCHEMA)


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
    assert "threads" not in run.config
    assert set(run.config) == {f.name for f in dataclasses.fields(RunConfig)} - {"threads"}
    assert run.swept() == {"drum_length": 0.2, "contrast": 0.5, "seed": 2}
    # without mu_ll in run:, the engine's mu_ll is used
    plain = study.expand_runs(study.validate_sweep({"drum_lengths": [0.2], "contrasts": [0.4], "seeds": [1]}, SCHEMA))
    assert plain["L20cm_c0.40_s1"].config["mu_ss"] == pytest.approx(0.4 * RunConfig().mu_ll)


def test_schema_run_keys_are_the_engine_keys():
    schema = yaml.safe_load(SCHEMA.read_text())
    run_keys = set(schema["properties"]["run"]["properties"])
    assert run_keys == {f.name for f in dataclasses.fields(RunConfig)} - set(study.SWEPT_KEYS)
    assert set(schema["properties"]["resources"]["properties"]) == set(study.RESOURCE_DEFAULTS)
    for key, value in study.RESOURCE_DEFAULTS.items():
        assert schema["properties"]["resources"]["properties"][key]["default"] == value


@pytest.mark.parametrize("changes, text", [
    ({"seeds": []}, "seeds: [] should be non-empty"),
    ({"contrasts": [-1.0]}, "contrasts[0]"),
    ({"bogus": 1}, "'bogus' was unexpected"),
    ({"run": {"seed": 4}}, "drum_length, mu_ss and seed are set by"),
    ({"run": {"fill_fraction": "lots"}}, "run.fill_fraction"),
])
def test_validate_sweep_names_the_key(changes, text):
    with pytest.raises(study.SweepError, match="invalid sweep config") as err:
        sweep(**changes)
    assert text in str(err.value)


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
    default = study.Study.from_file(REPO / "config" / "sweep.yaml", SCHEMA)
    sw = default.sweep
    assert len(sw["drum_lengths"]) >= 2 and len(sw["seeds"]) >= 2 and 1.0 in sw["contrasts"]
    cost = default.total_cost()
    # two cores, 60 minutes, at the nominal throughput with at least a 1.5x margin
    assert cost["core_seconds"] / 2 < 3600 / 1.5, cost
    smoke = study.Study.from_file(REPO / "config" / "smoke.yaml", SCHEMA)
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
    assert RunConfig.from_yaml(path).to_dict() == {**cfg, "threads": 1}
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
    out = {k: tmp_path / "summary" / k for k in ("o.csv", "o.png", "b.csv", "b.png")}
    tables = study.write_phase_diagrams(tmp_path / "summary" / "runs.csv", out["o.csv"], out["o.png"],
                                        out["b.csv"], out["b.png"])
    osc = pd.read_csv(out["o.csv"])
    assert len(osc) == 2 and (osc["fraction_oscillating"] == 0.5).all() and (osc["median_period_rotations"] == 4).all()
    assert len(tables["phase_bands"]) == 2
    for key in ("o.png", "b.png"):
        assert mpimg.imread(out[key]).ndim == 3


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
