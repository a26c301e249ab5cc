"""The Snakemake study's configurations, in temporary copies, without running a simulation.

1. a dry run of the default study (config/sweep.yaml) lists one simulate job per run, each with
   the priority that starts the longest first; every shipped study file dry-runs;
2. bad study files are refused before any job, with a message naming the key;
3. dry runs through the SLURM profiles parse them (partition and estimated resources show).

Apart from tests/test_workflow.py (the runs) so that the two files run side by side under
pytest-xdist. Every snakemake call has a hard timeout; its whole process group is killed on expiry.
"""

from __future__ import annotations

import copy
import json
import re

import pytest
import yaml
from wfhelpers import (NEEDS_SNAKEMAKE, copy_workflow, file_tree, job_counts, job_priorities, jobs_of, run_all,
                       snakemake, write_yaml)

from bandsim import study
from bandsim.params import RunConfig

pytestmark = NEEDS_SNAKEMAKE

# ---- 1. the default study -----------------------------------------------------------------------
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
    before = file_tree(root)
    rc, out = snakemake(["-n"], root)
    assert rc == 0, out[-4000:]
    assert file_tree(root) == before, "a dry run must leave the tree unchanged (parsing has no side effects)"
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


def test_paper_runs_dry_run_with_cluster_resources(tmp_path):
    root = copy_workflow(tmp_path / "wf")
    st = study.Study.from_file(root / "config" / "paper.yaml")
    assert st.ids == ["A", "B", "C"]
    grains = {r: st.estimate(r)["n_grains"] for r in st.ids}
    assert 50_000 <= grains["A"] <= 54_000 and 12_500 <= grains["B"] == grains["C"] <= 13_500
    a, b, c = (st.runs[r].run_config for r in st.ids)
    assert (a.drum_length, b.drum_length, c.drum_length) == (1.6, 0.4, 0.4)
    assert a.resolved.drum_radius == b.resolved.drum_radius == 0.096 and a.fill_fraction == 0.2 and a.sample_every_rev == 0.1
    # A at the study's dt (t_c/10) for 200 rev with snapshots every 25 rev; B and C at the paper's t_c/30
    assert (a.dt_fraction, b.dt_fraction, c.dt_fraction) == (10, 30, 30) and a.revolutions >= 200
    assert list(a.snapshot_revolutions) == list(range(0, 201, 25))
    assert {a.mu_ss, a.mu_ll, a.resolved.mu_sl, a.mu_sw, a.mu_lw} == {0.5}
    assert {b.mu_ss, b.mu_ll, b.resolved.mu_sl, b.mu_sw, b.mu_lw} == {0.6}
    assert (c.mu_ss, c.mu_ll, c.resolved.mu_sl, c.mu_sw, c.mu_lw, c.seed) == (0.3, 0.6, pytest.approx(0.45), 0.5, 0.5, b.seed)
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
    assert min(st.estimate(r)["runtime_min"] for r in st.ids) > 60  # a cluster's jobs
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
        # the reproductions end with their paper: folder (leads has none)
        assert (job_counts(out).get("paper"), st.paper) == ((1, st.paper) if name != "leads" else (None, None)), name
        assert all(f in out for f in st.paper_files()), name
    assert not (root / "results").exists()


def test_adaptive_study_dry_run_lists_round_0_with_its_cost(tmp_path):
    """config/adaptive.yaml: a dry run lists the starting grid's simulations with their runtime and
    mem_mb, the first plan, and the study line its cost and budget; through the SLURM profile too.
    A bad adaptive key is refused before any job."""
    root = copy_workflow(tmp_path / "wf")
    st = study.Study.from_file(root / "config" / "adaptive.yaml")
    bad = yaml.safe_load((root / "config" / "adaptive.yaml").read_text())
    bad["adaptive"]["max_rounds"] = 0
    write_yaml(bad, root / "config" / "bad_adaptive.yaml")
    res = run_all({"local": ["-n", "--cores", "2", "--configfile", "config/adaptive.yaml"],
                   "slurm": ["-n", "--profile", "profiles/slurm", "--configfile", "config/adaptive.yaml"],
                   "bad": ["-n", "--configfile", "config/bad_adaptive.yaml"]}, root)
    for name in ("local", "slurm"):
        rc, out = res[name]
        assert rc == 0, (name, out[-4000:])
        assert jobs_of(out, "simulate") == set(st.ids) and len(st.ids) == 16
        counts = job_counts(out)
        assert counts["plan_round"] == counts["round_summary"] == counts["round_start"] == 1
        assert f"{st.total_cost()['core_seconds'] / 3600:.3g} core-hours" in out
        assert "of a budget of 6 core-hours over at most 4 more rounds" in out
        for rid in st.ids:
            block = next(b for b in re.split(r"\n(?=\[.*\d{4}\]\n)", out)
                         if re.search(r"^(local)?rule simulate:", b, flags=re.M) and f"wildcards: run={rid}\n" in b)
            assert f"runtime={st.estimate(rid)['runtime_min']}" in block
    rc, out = res["bad"]
    assert rc != 0 and "adaptive.max_rounds: 0 is less than the minimum of 1" in out
    assert "Job stats" not in out
    assert not (root / "results").exists()


# ---- 2. bad study files ----------------------------------------------------------------------------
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


# ---- 3. SLURM profiles ---------------------------------------------------------------------------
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


