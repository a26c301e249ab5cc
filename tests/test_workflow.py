"""The Snakemake study (Snakefile, config/, workflow/, profiles/), run in temporary copies.

1. the smoke study (config/smoke.yaml) runs end to end into results/smoke/, longest runs first,
   printing the simulations done and the time left, and every summary file, table, figure and
   summary.md is there and well formed; the HTML report (--report-after-run, as `make study`)
   has every figure with its caption; two studies run one after the other leave both folders
   intact;
2. a dry run of the default study (config/sweep.yaml) lists one simulate job per run, each with
   the priority that starts the longest first; every shipped study file dry-runs;
3. bad study files are refused before any job, with a message naming the key;
4. adding a seed reruns only the new simulations, changing a physics key reruns them all,
   changing threads or resources reruns nothing (dry runs on the finished smoke study);
5. dry runs through the SLURM profiles parse them (partition and estimated resources show);
6. a run that fails leaves no output, and with --keep-going the other runs go on.

Every snakemake call has a hard timeout; its whole process group is killed on expiry. Note: on a
machine where SLURM's commands are installed but slurmctld is down, every snakemake start costs
~10 s (the SLURM executor plugin runs `scontrol show config` with a 10 s timeout when it is
imported), so the independent dry runs below are started concurrently.
"""

from __future__ import annotations

import copy
import json
import os
import re
import shutil

import numpy as np
import pytest
import yaml
from wfhelpers import (NEEDS_SNAKEMAKE, copy_workflow, job_counts, job_priorities, jobs_of, run_all, snakemake,
                       write_yaml)

from bandsim import study
from bandsim.params import RunConfig

pytestmark = NEEDS_SNAKEMAKE

SMOKE_TIMEOUT_S = int(os.environ.get("BANDSIM_SMOKE_TIMEOUT_S", "420"))  # ~1.5 min here when idle; a hang must fail
SMOKE_CORES = os.environ.get("BANDSIM_SMOKE_CORES", "2")  # 1 on a machine that is busy

METRIC_KEYS = {
    "rotations", "n_samples", "n_slices", "delta_seg", "delta_seg_left", "delta_seg_right",
    "delta_seg_mixed", "n_s_bands", "n_l_bands", "wall_bands", "band_min_width", "oscillating",
    "oscillation_period_rotations", "oscillation_strength", "oscillation_threshold",
    "radial_segregation", "drum_length", "rotation_rate", "n_small", "n_large", "seed", "mu_ss",
    "mu_ll", "contrast", "params", "analysis", "run_id", "axes", "wall_time_s",
    "particle_steps_per_s", "steps", "dt", "threads",
}
PHASE_OSC_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs", "n_oscillating", "measure", "is_control",
                     "over_threshold",
                     "over_threshold_low", "over_threshold_high", "over_threshold_by_seed", "above_threshold",
                     "p_value", "median_period_rotations", "window_from_rev_min", "window_from_rev_max",
                     "window_to_rev_min", "window_to_rev_max"]
PHASE_BAND_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs"] + [
    f"n_{s}_bands_{q}" for s in ("s", "l") for q in ("by_seed", "mode", "min", "max")] + [
    "final_from_rev_min", "final_to_rev_max"]
PHASE_CAP_COLUMNS = ["drum_length", "contrast", "n_seeds", "n_runs", "n_caps_s", "n_caps_l", "n_caps_mixed",
                     "n_caps_none", "cap_layer_majority", "cap_s_share_mean", "cap_s_share_bed"]
RUN_FIGURES = ("spacetime.png", "binary.png", "delta_seg.png")


# ---- 1. the smoke study --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The smoke study, run once with its report, as `make study` runs the default one:
    (directory, Study, snakemake output)."""
    root = copy_workflow(tmp_path_factory.mktemp("smoke"))
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/smoke.yaml",
                         "--report", "results/smoke/report.html", "--report-after-run"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, f"smoke study failed (rc {rc}):\n{out[-6000:]}"
    return root, study.Study.from_file(root / "config" / "smoke.yaml"), out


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
                                        "delta_seg_left_paper", "delta_seg_right_paper",
                                        "delta_seg_left_halfnorm", "delta_seg_right_halfnorm"]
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
    assert re.search(r"^study smoke: 3 of 8 simulations done.*; about .* left on \d+ cores?", out, flags=re.M)


def test_smoke_report_has_every_figure_with_caption(smoke):
    root, st, _ = smoke
    html = (root / "results" / "smoke" / "report.html").read_text()
    for rid in st.ids:
        for name in RUN_FIGURES:
            assert f"results/smoke/runs/{rid}/{name}" in html, (rid, name)
        for caption in ("Grey-scale space-time plot of run", "Binary space-time plot of run",
                        "Segregation function of run"):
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
    before_smoke = _tree(root / "results" / "smoke")
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/first.yaml"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    assert "numba_cache" not in job_counts(out)  # the shared cache
    first = _tree(root / "results" / "first")
    assert (root / "results" / "first" / "summary" / "summary.md").is_file()
    rc, out = snakemake(["--cores", SMOKE_CORES, "--configfile", "config/second.yaml"], root, SMOKE_TIMEOUT_S)
    assert rc == 0, out[-4000:]
    assert job_counts(out)["simulate"] == 1
    assert _tree(root / "results" / "first") == first, "the second study changed the first one's files"
    assert _tree(root / "results" / "smoke") == before_smoke
    second = root / "results" / "second"
    runs = [p.name for p in (second / "runs").iterdir()]
    assert runs == ["L5cm_c1.00_s1"] and (second / "summary" / "runs.csv").is_file()
    # same configuration, same seed: the same bits in both folders
    import xarray as xr

    with xr.open_dataset(root / "results" / "first" / "runs" / runs[0] / "cs.nc") as a, \
            xr.open_dataset(second / "runs" / runs[0] / "cs.nc") as b:
        assert np.array_equal(a["cs"].values, b["cs"].values)


# ---- 2. the default study -----------------------------------------------------------------------
def test_default_study_dry_run_lists_every_run(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    spec = yaml.safe_load((root / "config" / "sweep.yaml").read_text())
    expected = {study.run_id(length, c, s)
                for length in spec["drum_lengths"] for c in spec["contrasts"] for s in spec["seeds"]}
    assert len(spec["drum_lengths"]) >= 3 and len(spec["seeds"]) >= 2
    assert len(spec["contrasts"]) >= 3 and 1.0 in spec["contrasts"] and len(expected) >= 18
    # a marker of another engine (and a results folder) from an earlier study must survive parsing
    stale = root / "results" / ".numba_cache.0123456789abcdef.done"
    stale.parent.mkdir()
    stale.write_text(json.dumps({"engine_digest": "0123456789abcdef"}))
    before = _tree(root)
    rc, out = snakemake(["-n"], root)
    assert rc == 0, out[-4000:]
    assert _tree(root) == before, "a dry run must leave the tree unchanged (parsing has no side effects)"
    counts = job_counts(out)
    assert counts["simulate"] == counts["analyze_run"] == counts["run_config"] == len(expected)
    assert counts["numba_cache"] == counts["summarize"] == counts["phase_diagrams"] == counts["summary_md"] == 1
    assert jobs_of(out, "simulate") == expected
    assert "results/default/runs/" in out and "results/default/summary/summary.md" in out
    # the priority each simulation gets: higher for a longer run, so the longest start first
    st = study.Study.from_file(root / "config" / "sweep.yaml")
    priority = job_priorities(out, "simulate")
    assert priority == {rid: st.priority(rid) for rid in expected}
    by_time = sorted(expected, key=lambda r: st.estimate(r)["seconds"])
    assert [priority[r] for r in by_time] == sorted(priority.values())
    assert priority[by_time[-1]] > priority[by_time[0]]
    assert all(p > max(priority.values()) for p in job_priorities(out, "analyze_run").values())


def _tree(root):
    """Every file and folder under root with its size and mtime (Snakemake's own .snakemake/ aside)."""
    return {str(p.relative_to(root)): (p.is_dir(), p.stat().st_size if p.is_file() else 0, p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if ".snakemake" not in p.relative_to(root).parts}


def test_paper_runs_dry_run_with_cluster_resources(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    st = study.Study.from_file(root / "config" / "paper.yaml")
    assert st.ids == ["A", "B", "C"]
    grains = {r: st.estimate(r)["n_grains"] for r in st.ids}
    assert 50_000 <= grains["A"] <= 54_000 and 12_500 <= grains["B"] == grains["C"] <= 13_500
    a, b, c = (st.runs[r].run_config for r in st.ids)
    assert (a.drum_length, b.drum_length, c.drum_length) == (1.6, 0.4, 0.4)
    assert a.R_d == b.R_d == 0.096 and a.fill_fraction == 0.2 and a.dt_fraction == 30 and a.sample_every_rev == 0.1
    assert {a.mu_ss, a.mu_ll, a.mu_small_large, a.mu_sw, a.mu_lw} == {0.5}
    assert {b.mu_ss, b.mu_ll, b.mu_small_large, b.mu_sw, b.mu_lw} == {0.6}
    assert (c.mu_ss, c.mu_ll, c.mu_small_large, c.mu_sw, c.mu_lw, c.seed) == (0.3, 0.6, pytest.approx(0.45), 0.5, 0.5, b.seed)
    assert 100 <= a.revolutions <= 1000
    rc, out = snakemake(["-n", "--cores", "16", "--configfile", "config/paper.yaml"], root)
    assert rc == 0, out[-4000:]
    assert jobs_of(out, "simulate") == {"A", "B", "C"} and "phase_diagrams" not in job_counts(out)
    for block in re.split(r"\n(?=\[.*\d{4}\]\n)", out):
        match = re.search(r"wildcards: run=(\S+)", block)
        if re.search(r"^rule simulate:", block, flags=re.M) and match:
            est, run = st.estimate(match.group(1)), st.runs[match.group(1)]
            resources = re.search(r"resources: (.*)", block).group(1)
            assert f"runtime={est['runtime_min']}" in resources and f"mem_mb={est['mem_mb']}" in resources
            assert re.search(rf"threads: {run.threads}\b", block), block
    assert st.estimate("A")["runtime_min"] > st.estimate("B")["runtime_min"] > 60  # a cluster's job
    assert not (root / "results").exists()


def test_partial_configfile_is_layered_on_the_default_study(tmp_path):
    """A --configfile without `base:` changes only what it names: the default study's lengths and
    run keys stay (they used to fall back to the engine's defaults: another dt, mu_LL, slices)."""
    root = copy_workflow(tmp_path / "wf")
    write_yaml({"seeds": [7], "run": {"revolutions": 3}}, root / "config" / "partial.yaml")
    spec = yaml.safe_load((root / "config" / "sweep.yaml").read_text())
    default = spec["run"]
    length_cm = round(100 * spec["drum_lengths"][0])
    target = f"results/partial/runs/L{length_cm}cm_c{spec['contrasts'][0]:.2f}_s7/config.yaml"
    rc, out = snakemake([target, "--cores", "1", "--configfile", "config/partial.yaml"], root)
    assert rc == 0, out[-4000:]
    assert "layered on" in out and "sweep.yaml" in out
    cfg = yaml.safe_load((root / target).read_text())
    engine = RunConfig()
    # keys where the default study differs from the engine's defaults: they must be the study's
    for key in ("dt_fraction", "mu_ll", "slice_width", "revolutions"):
        assert default[key] != getattr(engine, key), key
    assert cfg["dt_fraction"] == default["dt_fraction"] and cfg["mu_ll"] == default["mu_ll"]
    assert cfg["slice_width"] == default["slice_width"] and cfg["revolutions"] == 3
    assert cfg["seed"] == 7 and cfg["drum_radius"] == default["drum_radius"]
    assert cfg["drum_length"] == spec["drum_lengths"][0]


def test_broken_accuracy_settings_stop_only_the_accuracy_target(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    (root / "config" / "accuracy.yaml").write_text("dt_fractions: [3]\nbogus: 1\n")
    res = run_all({"main": ["-n", "--configfile", "config/smoke.yaml"],
                   "accuracy": ["accuracy", "-n", "--configfile", "config/smoke.yaml"]}, root)
    assert res["main"][0] == 0, res["main"][1][-3000:]
    rc, out = res["accuracy"]
    assert rc != 0 and "invalid accuracy settings" in out and "bogus" in out, out[-3000:]


def test_grid_of_other_keys_dry_runs(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    st = study.Study.from_file(root / "config" / "endwalls.yaml")
    seeds = yaml.safe_load((root / "config" / "endwalls.yaml").read_text())["seeds"]
    assert st.phase_axes == ("mu_cap", "fill_fraction") and len(st.ids) == 3 * 2 * len(seeds)
    rc, out = snakemake(["-n", "--configfile", "config/endwalls.yaml"], root)
    assert rc == 0, out[-4000:]
    assert jobs_of(out, "simulate") == set(st.ids) and job_counts(out)["phase_diagrams"] == 1
    assert "results/endwalls/runs/" in out


LONG_RUN_CONFIGS = ("reproduce", "reproduce_explicit", "reproduce_seeds", "explicit_slice", "leads", "paper")


def test_study_files_for_the_long_runs_dry_run(tmp_path):
    """Each runs with one `snakemake --cores 2 --configfile FILE`, into its own folder."""
    root = copy_workflow(tmp_path / "wf")
    res = run_all({name: ["-n", "--cores", "2", "--configfile", f"config/{name}.yaml"] for name in LONG_RUN_CONFIGS},
                  root)
    for name, (rc, out) in res.items():
        assert rc == 0, (name, out[-4000:])
        st = study.Study.from_file(root / "config" / f"{name}.yaml")
        assert jobs_of(out, "simulate") == set(st.ids), name
        assert f"results/{name}/summary/summary.md" in out and "phase_diagrams" not in job_counts(out)
        priority = job_priorities(out, "simulate")
        longest = st.longest_first()[0]
        assert priority[longest] == max(priority.values()), (name, priority)
    assert not (root / "results").exists()


# ---- 3. bad study files ----------------------------------------------------------------------------
def _set(key, value):
    return lambda c: c.__setitem__(key, value)


def _set_run(key, value):
    return lambda c: c["run"].__setitem__(key, value)


BAD_STUDIES = {  # case: (change to config/smoke.yaml, text the message must contain)
    "unknown_key": (_set("colour", "red"), "'colour' was unexpected"),
    "unknown_run_key": (_set_run("fill_fration", 0.3), "'fill_fration' was unexpected"),
    "design_key_in_run": (_set_run("seed", 3), "run.seed is set by the design (seeds)"),
    "old_key": (_set("sweep", {"fill_fraction": [0.2]}), "is now called grid:"),
    "reserved_name": (_set("name", "accuracy"), "name: 'accuracy' is reserved"),
    "bad_name": (_set("name", "my results"), "name: 'my results' is not a folder name"),
    "bad_measure": (_set("analysis", {"oscillation_measure": "peak"}), "analysis.oscillation_measure: 'peak' is not one of"),
    "two_designs": (_set("runs", {"B": {"mu_ss": 0.6}}), "a study names one design"),
    "wrong_type": (_set("seeds", [1, 2.5]), "seeds[1]: 2.5 is not of type 'integer'"),
    "wrong_type_run": (_set_run("revolutions", "many"), "run.revolutions: 'many' is not of type 'number'"),
    "empty_list": (_set("drum_lengths", []), "drum_lengths: [] should be non-empty"),
    "contrast_out_of_range": (_set("contrasts", [0.0, 1.0]), "contrasts[0]: 0.0 is less than or equal to"),
    "length_out_of_range": (_set("drum_lengths", [0.05, 12.0]), "drum_lengths[1]: 12.0 is greater than"),
    "gamma0_out_of_range": (_set_run("gamma0", 2e6), "run.gamma0: 2000000.0 is greater than the maximum"),
    "new_key_wrong": (_set_run("friction_solver", "lammps"), "run.friction_solver: 'lammps' is not one of"),
    "duplicate_value": (_set("contrasts", [0.5, 0.5]), "contrasts: [0.5, 0.5] has non-unique elements"),
    "engine_range": (_set_run("drum_radius", 0.005), "drum_radius = 0.005 is too narrow"),
}


@pytest.fixture(scope="module")
def bad_dry_runs(tmp_path_factory):
    """Every bad study of BAD_STUDIES dry-run at once in one copy: {case: (rc, output)}; and the root."""
    root = copy_workflow(tmp_path_factory.mktemp("bad"))
    base = yaml.safe_load((root / "config" / "smoke.yaml").read_text())
    calls = {}
    for case, (change, _) in BAD_STUDIES.items():
        data = copy.deepcopy(base)
        change(data)
        write_yaml(data, root / "config" / f"bad_{case}.yaml")
        calls[case] = ["-n", "--configfile", f"config/bad_{case}.yaml"]
    return root, run_all(calls, root)


@pytest.mark.parametrize("case", sorted(BAD_STUDIES))
def test_bad_study_is_refused_before_any_job(bad_dry_runs, case):
    root, results = bad_dry_runs
    rc, out = results[case]
    assert rc != 0, out[-3000:]
    assert BAD_STUDIES[case][1] in out, out[-3000:]
    assert "Job stats" not in out and "Building DAG" not in out
    assert not (root / "results").exists()


# ---- 4. what reruns ------------------------------------------------------------------------------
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


# ---- 5. SLURM profiles ---------------------------------------------------------------------------
def test_slurm_profiles_dry_run(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    st = study.Study.from_file(root / "config" / "sweep.yaml")
    smoke = study.Study.from_file(root / "config" / "smoke.yaml")
    res = run_all({"slurm": ["-n", "--profile", "profiles/slurm"],
                   "local": ["-n", "--profile", "profiles/slurm-local", "--configfile", "config/smoke.yaml"]}, root)
    for name, (rc, out) in res.items():
        assert rc == 0, (name, out[-4000:])

    for name, partition, s in (("slurm", "CHANGE_ME", st), ("local", "local", smoke)):
        out = res[name][1]
        assert f"Using profile profiles/{'slurm' if name == 'slurm' else 'slurm-local'}" in out
        assert job_counts(out)["simulate"] == len(s.ids)
        for block in re.split(r"\n(?=\[.*\d{4}\]\n)", out):
            match = re.search(r"wildcards: run=(\S+)", block)
            if not re.search(r"^rule simulate:", block, flags=re.M) or not match:
                continue
            est = s.estimate(match.group(1))
            resources = re.search(r"resources: (.*)", block).group(1)
            assert f"slurm_partition={partition}" in resources, resources
            assert f"runtime={est['runtime_min']}" in resources and f"mem_mb={est['mem_mb']}" in resources
    assert not (root / "results").exists()


# ---- 6. a failing run -----------------------------------------------------------------------------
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
