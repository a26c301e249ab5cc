"""The Snakemake study (Snakefile, config/, workflow/, profiles/), run in temporary copies.

1. the smoke study (config/smoke.yaml) runs end to end into results/smoke/, longest runs first,
   printing the simulations done and the time left, and every summary file, table, figure and
   summary.md is there and well formed; the HTML report (--report-after-run, as `make study`)
   has every figure with its caption; two studies run one after the other leave both folders
   intact;
2. adding a seed reruns only the new simulations, changing a physics key reruns them all,
   changing threads or resources reruns nothing (dry runs on the finished smoke study);
3. a run that fails leaves no output, and with --keep-going the other runs go on.

Every snakemake call has a hard timeout; its whole process group is killed on expiry. Note: on a
machine where SLURM's commands are installed but slurmctld is down, every snakemake start costs
~10 s (the SLURM executor plugin runs `scontrol show config` with a 10 s timeout when it is
imported). The dry runs of the shipped and the bad study files are tests/test_workflow_config.py.
"""

from __future__ import annotations

import copy
import json
import re
import shutil

import numpy as np
import pytest
import yaml
from wfhelpers import (NEEDS_SNAKEMAKE, SMOKE_CORES, SMOKE_TIMEOUT_S, file_tree, job_counts, jobs_of, run_all,
                       snakemake, write_yaml)

from bandsim import study
from bandsim.params import RunConfig

pytestmark = NEEDS_SNAKEMAKE


METRIC_KEYS = {
    "rotations", "n_samples", "n_slices", "delta_seg", "delta_seg_left", "delta_seg_right",
    "delta_seg_mixed", "n_s_bands", "n_l_bands", "wall_bands", "band_min_width", "oscillating",
    "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold",
    "radial_segregation", "drum_length", "rotation_rate", "n_small", "n_large", "seed", "mu_ss",
    "mu_ll", "contrast", "params", "analysis", "run_id", "axes", "wall_time_s",
    "particle_steps_per_s", "steps", "dt", "threads",
}
PHASE_OSC_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs", "n_oscillating", "fraction_oscillating",
                     "median_period_rotations", "measure", "is_control", "over_threshold",
                     "over_threshold_low", "over_threshold_high", "over_threshold_by_seed", "above_threshold",
                     "ratio", "ci_low", "ci_high", "p_value", "p_adjusted", "called", "component",
                     "window_from_rev_min", "window_from_rev_max", "window_to_rev_min", "window_to_rev_max"]
PHASE_BAND_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs"] + [
    f"n_{s}_bands_{q}" for s in ("s", "l") for q in ("by_seed", "mode", "min", "max")] + [
    "final_from_rev_min", "final_to_rev_max"]
PHASE_CAP_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs", "n_caps_s", "n_caps_l", "n_caps_mixed",
                     "n_caps_none", "cap_layer_majority", "cap_s_share_mean", "cap_s_share_bed"]
RUN_FIGURES = ("spacetime.png", "binary.png", "delta_seg.png", "drum_3d.png")  # every smoke run has a snapshot


# ---- 1. the smoke study (the fixture `smoke`: tests/conftest.py) ------------------------------------
def test_smoke_study_outputs(smoke):
    import matplotlib.image as mpimg
    import pandas as pd

    root, st, out = smoke
    results = root / "results" / "smoke"
    assert sorted(p.name for p in (root / "results").iterdir() if not p.name.startswith(".")) in (
        ["smoke"], ["first", "second", "smoke"])  # nothing outside the study's folder but the shared cache
    assert sorted(p.name for p in results.iterdir()) == ["benchmarks", "logs", "report.html", "runs", "summary"]
    n = len(st.ids)
    spec = st.config
    assert n == len(spec["drum_lengths"]) * len(spec["contrasts"]) * len(spec["seeds"]) == 8

    # the Numba cache was compiled once, before any simulation started; its marker names the engine
    assert (root / study.numba_marker()).is_file()
    assert out.index("(Rule: numba_cache)") < out.index("rule simulate:")

    runs = pd.read_csv(results / "summary" / "runs.csv")
    assert list(runs.columns) == study.RUNS_COLUMNS
    assert len(runs) == n and set(runs["run_id"]) == set(st.ids)
    assert set(runs["drum_length"]) == set(spec["drum_lengths"])
    assert set(runs["contrast"]) == set(spec["contrasts"]) and set(runs["seed"]) == set(spec["seeds"])
    assert np.allclose(runs["mu_ss"], runs["contrast"] * runs["mu_ll"])
    assert (runs["n_grains"] == runs["n_small"] + runs["n_large"]).all() and (runs["n_grains"] > 200).all()
    assert runs["rotations"].between(1.99, 2.01).all()
    for col in ("delta_seg", "delta_seg_left", "delta_seg_right", "delta_seg_mixed"):
        assert runs[col].between(0, 2).all(), col
    assert (runs["wall_time_s"] > 0).all() and (runs["particle_steps_per_s"] > 0).all()
    assert runs["oscillating"].isin([True, False]).all()
    # a mixed bed (the tiny smoke runs) has no wall band: empty cells
    assert set(runs["wall_band_left"].dropna()) <= {"S", "L"} and set(runs["wall_band_right"].dropna()) <= {"S", "L"}

    cells = len(spec["drum_lengths"]) * len(spec["contrasts"])
    osc = pd.read_csv(results / "summary" / "phase_oscillation.csv")
    bands = pd.read_csv(results / "summary" / "phase_bands.csv")
    assert list(osc.columns) == PHASE_OSC_COLUMNS and list(bands.columns) == PHASE_BAND_COLUMNS
    assert len(osc) == len(bands) == cells
    assert (osc["n_seeds"] == len(spec["seeds"])).all() and (bands["n_runs"] == len(spec["seeds"])).all()

    caps = pd.read_csv(results / "summary" / "phase_cap_layer.csv")
    assert list(caps.columns) == PHASE_CAP_COLUMNS and len(caps) == cells
    counts = caps[["n_caps_s", "n_caps_l", "n_caps_mixed", "n_caps_none"]].sum(axis=1)
    assert (counts == 2 * caps["n_runs"]).all()  # two caps per run, each counted once
    assert caps["cap_s_share_bed"].between(0, 1).all() and caps["cap_s_share_mean"].dropna().between(0, 1).all()

    assert (osc["measure"] == "strength").all() and osc["over_threshold"].between(0, 100).all()
    for col in ("n_s_bands_mode", "n_l_bands_mode", "n_s_bands_min", "n_l_bands_max"):
        assert (bands[col] == bands[col].round()).all(), col  # whole bands, never a fractional median
    assert bands["n_s_bands_by_seed"].str.fullmatch(r"s1:\d+, s2:\d+").all()
    md = (results / "summary" / "summary.md").read_text()
    assert md.startswith("# Study smoke: 8 runs, 4 cells") and md.count("\n| ") == cells + 2  # header, rule, a row per cell
    assert "paper's convention" in md and "1 % threshold" in md

    pngs = [results / "summary" / f"{name}.png" for name in ("phase_oscillation", "phase_bands", "phase_cap_layer")]
    for rid in st.ids:
        run_dir = results / "runs" / rid
        metrics = json.loads((run_dir / "metrics.json").read_text())
        assert METRIC_KEYS <= set(metrics), METRIC_KEYS - set(metrics)
        assert metrics["run_id"] == rid and metrics["axes"] == st.runs[rid].axes
        assert metrics["analysis_window_source"] in ("pre_merging", "default")
        series = pd.read_csv(run_dir / "delta_seg.csv")
        assert list(series.columns) == ["rotation", "time_s", "delta_seg", "delta_seg_left", "delta_seg_right",
                                        "delta_seg_left_paper", "delta_seg_right_paper"]
        assert len(series) == metrics["n_samples"]
        cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
        assert not set(study.RUNTIME_KEYS) & set(cfg) and RunConfig.from_dict(cfg).to_dict()["seed"] == st.runs[rid].seed
        assert (run_dir / "cs.nc").is_file() and not list(run_dir.glob("cs.nc.checkpoint*"))
        assert not (run_dir / "cs.partial.nc").exists()
        assert metrics["engine_digest"] == study.engine_source_digest() and metrics["complete"] == 1
        assert (results / "logs" / "simulate" / f"{rid}.log").is_file()
        assert (results / "benchmarks" / "simulate" / f"{rid}.tsv").is_file()
        pngs += [run_dir / name for name in RUN_FIGURES]
    for png in pngs:
        image = mpimg.imread(png)
        assert image.ndim == 3 and min(image.shape[:2]) > 200, png
        assert image[..., :3].std() > 0.01, f"{png} is blank"


def test_smoke_runs_longest_first_and_shows_the_time_left(smoke):
    """The simulations start longest first (their log's start line), and each finished one
    prints how many are done and the time left."""
    root, st, out = smoke
    logs = root / "results" / "smoke" / "logs" / "simulate"
    started = {rid: (logs / f"{rid}.log").read_text().splitlines()[0] for rid in st.ids}
    assert all(line.startswith("started ") for line in started.values())
    longest = max(st.estimate(r)["seconds"] for r in st.ids)
    long_runs = [r for r in st.ids if st.estimate(r)["seconds"] == longest]
    short_runs = [r for r in st.ids if r not in long_runs]
    assert long_runs and short_runs
    # ISO times of one zone sort as text: every long run started no later than the first short one
    assert max(started[r] for r in long_runs) <= min(started[r] for r in short_runs), started
    lines = re.findall(r"^study smoke: (\d+) of 8 simulations done.*$", out, flags=re.M)
    assert lines[0] == "0" and lines[-1] == "8" and len(lines) == 9, lines  # at start, then after each run
    # two runs that end together may both print the later count, so no particular count is sure to
    # appear; every line before the last must give the time left
    partial = re.findall(r"^study smoke: [1-7] of 8 simulations done.*$", out, flags=re.M)
    assert partial and all(re.search(r"; about .* left on \d+ cores? \(the finished runs took", x) for x in partial), partial


def test_smoke_report_has_every_figure_with_caption(smoke):
    root, st, _ = smoke
    html = (root / "results" / "smoke" / "report.html").read_text()
    for rid in st.ids:
        for name in RUN_FIGURES:
            assert f"results/smoke/runs/{rid}/{name}" in html, (rid, name)
        for caption in ("Grey-scale space-time plot of run", "Binary space-time plot of run",
                        "Segregation function of run", "The drum of run"):
            assert f"{caption} {rid}" in html, (caption, rid)
    for name in ("phase_oscillation.png", "phase_bands.png", "phase_cap_layer.png", "runs.csv", "summary.md"):
        assert f"results/smoke/summary/{name}" in html
    assert "Oscillation phase diagram" in html and "Band-count phase diagram" in html
    assert "End-cap layer phase diagram" in html and "drum_length across, contrast up" in html
    assert "Summary table of study smoke" in html


def test_two_studies_leave_each_others_folders_intact(smoke):
    """One study never changes a file of another: the one-run smoke study under two names, run
    one after the other in the same workflow folder (with the smoke study's Numba cache)."""
    root, _, _ = smoke
    one_run = {"base": "config/smoke.yaml", "drum_lengths": [0.05], "contrasts": [1.0], "seeds": [1]}
    for name in ("first", "second"):
        write_yaml(one_run, root / "config" / f"{name}.yaml")
    before_smoke = file_tree(root / "results" / "smoke")
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/first.yaml"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    assert "numba_cache" not in job_counts(out)  # the shared cache
    first = file_tree(root / "results" / "first")
    assert (root / "results" / "first" / "summary" / "summary.md").is_file()
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/second.yaml"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    assert job_counts(out)["simulate"] == 1
    assert file_tree(root / "results" / "first") == first, "the second study changed the first one's files"
    assert file_tree(root / "results" / "smoke") == before_smoke
    second = root / "results" / "second"
    runs = [p.name for p in (second / "runs").iterdir()]
    assert runs == ["L5cm_c1.00_s1"] and (second / "summary" / "runs.csv").is_file()
    # same configuration, same seed: the same bits in both folders
    import xarray as xr

    with xr.open_dataset(root / "results" / "first" / "runs" / runs[0] / "cs.nc") as a, \
            xr.open_dataset(second / "runs" / runs[0] / "cs.nc") as b:
        assert np.array_equal(a["cs"].values, b["cs"].values)


# ---- 2. what reruns ------------------------------------------------------------------------------
def test_rerun_only_what_changed(smoke):
    root, st, _ = smoke
    base = yaml.safe_load((root / "config" / "smoke.yaml").read_text())
    base["name"] = "smoke"  # changes of the smoke study itself, in its folder
    new_seed = max(base["seeds"]) + 1
    plus_seed = copy.deepcopy(base)
    plus_seed["seeds"].append(new_seed)
    physics = copy.deepcopy(base)
    physics["run"]["mu_sw"] = 0.4
    runtime_only = copy.deepcopy(base)
    runtime_only["run"]["threads"] = 2
    runtime_only["run"]["max_overlap"] = 0.5  # keys that change no result bit are runtime keys
    runtime_only["run"]["checkpoint_every_rev"] = 1.0
    runtime_only["resources"]["safety_factor"] = 3.0
    calls = {"same": ["-n", "--configfile", "config/smoke.yaml"]}
    for name, data in (("plus_seed", plus_seed), ("physics", physics), ("runtime_only", runtime_only)):
        write_yaml(data, root / "config" / f"{name}.yaml")
        calls[name] = ["-n", "--configfile", f"config/{name}.yaml"]
    res = run_all(calls, root)
    for name, (rc, out) in res.items():
        assert rc == 0, (name, out[-3000:])

    assert "Nothing to be done" in res["same"][1]
    assert "Nothing to be done" in res["runtime_only"][1], res["runtime_only"][1][-3000:]

    new_ids = {study.run_id(length, c, new_seed) for length in base["drum_lengths"] for c in base["contrasts"]}
    out = res["plus_seed"][1]
    assert jobs_of(out, "simulate") == new_ids
    assert jobs_of(out, "analyze_run") == new_ids
    assert job_counts(out)["summarize"] == 1 and "numba_cache" not in job_counts(out)

    out = res["physics"][1]
    assert jobs_of(out, "run_config") == set(st.ids)
    assert jobs_of(out, "simulate") == set(st.ids)
    assert job_counts(out)["simulate"] == len(st.ids)


# ---- 3. a failing run -----------------------------------------------------------------------------
def test_failed_run_leaves_no_output_and_the_rest_goes_on(smoke, tmp_path):
    root, st, _ = smoke
    work = tmp_path / "wf"
    shutil.copytree(root, work, symlinks=True)  # keeps mtimes and .snakemake/ metadata
    runs = work / "results" / "smoke" / "runs"
    bad, new = st.ids[0], st.ids[-1]
    cfg = yaml.safe_load((runs / bad / "config.yaml").read_text())
    cfg["fill_fraction"] = 0.9  # out of range: `bandsim run` exits 2 before simulating
    (runs / bad / "config.yaml").write_text(yaml.safe_dump(cfg))
    shutil.rmtree(runs / new)  # a run still to do
    rc, out = snakemake(["--cores", SMOKE_CORES, "--keep-going", "--configfile", "config/smoke.yaml"], work,
                        SMOKE_TIMEOUT_S)
    assert rc != 0, out[-4000:]
    assert "Error in rule simulate" in out and f"results/smoke/runs/{bad}/cs.nc" in out
    assert not (runs / bad / "cs.nc").exists() and not list((runs / bad).glob("*.nc*"))
    log = (work / "results" / "smoke" / "logs" / "simulate" / f"{bad}.log").read_text()
    assert "fill_fraction = 0.9 is out of range" in log
    assert (runs / new / "metrics.json").is_file() and (runs / new / "spacetime.png").is_file()
    summary = work / "results" / "smoke" / "summary" / "runs.csv"
    assert summary.stat().st_mtime < (runs / new / "metrics.json").stat().st_mtime  # not rebuilt
