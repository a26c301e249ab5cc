"""Tests of the LAMMPS peer tools: `pytest benchmarks/lammps` (not in the default suite, which
collects tests/ only). The tests marked `lammps` need `lmp` (Debian's lammps) and are skipped
without it; the others check the deck, the data file, the parsers and the statistics."""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import contact_check  # noqa: E402
import crosscheck_analysis  # noqa: E402
import crosscheck_lammps  # noqa: E402
import crosscheck_plan  # noqa: E402
import crosscheck_stats  # noqa: E402
import lmpdrum  # noqa: E402
from bandsim.params import RunConfig  # noqa: E402

needs_lammps = pytest.mark.skipif(shutil.which("lmp") is None or shutil.which("mpirun") is None,
                                  reason="lmp / mpirun not installed (apt-get install lammps openmpi-bin)")


def test_law_fields_give_gamma_t_per_pair():
    cfg = RunConfig(mu_ss=0.3, mu_ll=0.6, mu_sw=0.5, mu_lw=0.4)
    f = lmpdrum.law_fields(cfg)
    for name, p in cfg.pair_table().items():
        assert float(f[f"K_{name}"]) == p["k"]
        assert float(f[f"ETA_{name}"]) == p["gamma"]
        assert math.isclose(float(f[f"X_{name}"]) * p["gamma"], cfg.gamma_t, rel_tol=1e-14)
        assert float(f[f"MU_{name}"]) == p["mu"]
    assert math.isclose(float(f["MU_SL"]), 0.45)  # (mu_ss + mu_ll) / 2
    # docs/model.md: SS k = 120 N/m, eta_n = 1.08e-3 kg/s, x = 5555.56 for gamma_t = 6 kg/s
    assert math.isclose(float(f["X_SS"]), 5555.555555, rel_tol=1e-9)


def test_deck_is_complete_and_per_species():
    cfg = RunConfig()
    deck = lmpdrum.render_deck(cfg, "bed.data", lmpdrum.benchmark_output(10, 20), nproc=2)
    body = [ln for ln in deck.splitlines() if not ln.lstrip().startswith("#")]
    assert not any("@" in ln for ln in body)
    assert sum(ln.startswith("pair_coeff") for ln in body) == 3
    walls = [ln for ln in body if "wall/gran/region" in ln]
    assert [ln.split()[2] for ln in walls] == ["small", "large"]  # fix ID GROUP ...
    assert "hooke 240.0 0.00432" in walls[0] and "hooke 480.0 0.01728" in walls[1]
    assert all("limit_damping" in ln for ln in body if "damping velocity" in ln)
    assert "processors      1 1 2" in deck
    assert f"cylinder z 0 0 {cfg.resolved.drum_radius!r} 0 {cfg.drum_length!r} side in" in deck
    unclipped = lmpdrum.render_deck(cfg, "bed.data", "", limit_damping=False)
    assert "limit_damping" not in "\n".join(ln for ln in unclipped.splitlines() if not ln.startswith("#"))


def test_data_file_round_trip(tmp_path):
    cfg = RunConfig(drum_length=0.05, n_grains=20)
    rng = np.random.default_rng(3)
    species = np.array([0, 1] * 10)
    bed = dict(pos=rng.uniform(-0.01, 0.01, (20, 3)) + [0, 0, 0.02], vel=rng.normal(size=(20, 3)),
               omega=rng.normal(size=(20, 3)), species=species,
               radius=np.where(species == 0, cfg.r_small, cfg.resolved.r_large))
    path = lmpdrum.write_data(tmp_path / "bed.data", bed, cfg)
    lines = path.read_text().splitlines()
    assert "20 atoms" in lines and "2 atom types" in lines
    a = lines.index("Atoms # sphere") + 2
    atoms = np.array([ln.split() for ln in lines[a:a + 20]], dtype=float)
    v = lines.index("Velocities") + 2
    vels = np.array([ln.split() for ln in lines[v:v + 20]], dtype=float)
    assert np.array_equal(atoms[:, 0], np.arange(1, 21)) and np.array_equal(atoms[:, 1], species + 1)
    assert np.array_equal(atoms[:, 2], 2 * bed["radius"]) and np.all(atoms[:, 3] == cfg.density)
    assert np.array_equal(atoms[:, 4:7], bed["pos"])  # exact: the shortest round-trip text
    assert np.array_equal(vels[:, 1:4], bed["vel"]) and np.array_equal(vels[:, 4:7], bed["omega"])
    # in bandsim's memory order: rows permuted, each id still with its own grain
    order = rng.permutation(20)
    lines = lmpdrum.write_data(tmp_path / "b2.data", dict(bed, memory_order=order), cfg).read_text().splitlines()
    atoms = np.array([ln.split() for ln in lines[a:a + 20]], dtype=float)
    assert np.array_equal(atoms[:, 0], order + 1) and np.array_equal(atoms[:, 4:7], bed["pos"][order])
    with pytest.raises(ValueError, match="permutation"):
        lmpdrum.write_data(tmp_path / "b3.data", dict(bed, memory_order=np.zeros(20, int)), cfg)


def test_loop_time_and_breakdown_parse():
    log = ("Loop time of 0.5 on 2 procs for 2000 steps with 13000 atoms\n\n"
           "MPI task timing breakdown:\nSection |  min time  |  avg time  |  max time  |%varavg| %total\n"
           "---\nPair    | 0.1 | 0.2 | 0.3 | 0.3 | 39.00\nNeigh   | 0.1 | 0.1 | 0.1 | 0.0 | 20.50\n")
    (row,) = lmpdrum.loop_times(log)
    assert row["particle_steps_per_s"] == 13000 * 2000 / 0.5 and row["procs"] == 2
    assert lmpdrum.time_breakdown(log) == {"Pair": 39.0, "Neigh": 20.5}


def _dump_frame(step, rows):
    head = (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n"
            "-1 1\n-1 1\n0 1\nITEM: ATOMS " + " ".join(lmpdrum.DUMP_COLUMNS) + "\n")
    return head + "".join(" ".join(str(x) for x in r) + "\n" for r in rows)


def test_read_dump(tmp_path):
    rows = [[1, 1] + [0.1] * 9, [2, 2] + [0.2] * 9]
    path = tmp_path / "d.dump"
    path.write_text(_dump_frame(0, rows) + _dump_frame(10, rows))
    frames = list(lmpdrum.read_dump(path, 2))
    assert [f[0] for f in frames] == [0, 10] and frames[1][1].shape == (2, 11)
    path.write_text(_dump_frame(0, rows) + _dump_frame(10, rows[:1]))
    with pytest.raises(lmpdrum.LammpsError, match="atoms lost"):
        list(lmpdrum.read_dump(path, 2))


def test_lammps_frame_goes_through_the_engine_recorder():
    """A LAMMPS frame is sampled by bandsim's own Recorder: the same counts as for a System."""
    from bandsim.recorder import Recorder

    cfg = RunConfig(drum_length=0.05, n_grains=100, revolutions=0.2, sample_every_rev=0.1)
    rng = np.random.default_rng(1)
    sp = (rng.random(100) < 0.5).astype(np.int8)
    r = np.where(sp == 0, cfg.r_small, cfg.resolved.r_large)
    pos = np.column_stack([rng.uniform(-0.03, 0.03, 100), rng.uniform(-0.03, 0.0, 100),
                           rng.uniform(r, cfg.drum_length - r)])
    rec = Recorder(cfg)
    rec.sample(crosscheck_lammps.Frame(0.0, pos, r, sp, 1.5))
    assert rec.rows["cs"][0].sum() == (sp == 0).sum() and rec.rows["cl"][0].sum() == (sp == 1).sum()
    assert rec.rows["kinetic_energy"][0] == 1.5 and rec.rows["time"][0] == 0.0


def test_mean_ci_and_welch():
    n, mean, half = crosscheck_stats.mean_ci([1.0, 2.0, 3.0])
    assert n == 3 and mean == 2.0 and math.isclose(half, 4.302652729911275 / math.sqrt(3), rel_tol=1e-9)
    assert math.isnan(crosscheck_stats.mean_ci([1.0])[2])
    diff, half = crosscheck_stats.welch_ci([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert diff == 0.0 and half > 0 and crosscheck_stats.consistent(diff, half) == "yes"
    diff, half = crosscheck_stats.welch_ci([10.0, 10.1, 9.9], [1.0, 1.1, 0.9])
    assert crosscheck_stats.consistent(diff, half) == "NO"


def test_delta_seg_series_counts_the_samples_whose_interval_excludes_zero():
    """comparisons.csv's delta_seg_series row: how many samples (after the first) differ beyond
    the Welch interval; 0 for two variants with the same runs, all for well-separated ones."""
    sc = crosscheck_plan.Scene("main", 300, 1.0, ["bandsim", "lammps"])
    rng = np.random.default_rng(4)

    def runs(offset):
        return [dict({k: 0.0 for k in crosscheck_analysis.METRICS}, delta_seg=offset + 0.01 * rng.normal(size=11),
                     cap_profile=np.ones(3)) for _ in range(4)]

    a = runs(0.2)
    same = {r["metric"]: r for r in crosscheck_analysis.comparison_rows(sc, "bandsim", "lammps", a, a)}
    assert same["delta_seg_series"]["consistent"] == "0/10 samples differ"
    apart = {r["metric"]: r for r in crosscheck_analysis.comparison_rows(sc, "bandsim", "lammps", a, runs(0.5))}
    assert apart["delta_seg_series"]["consistent"] == "10/10 samples differ"
    assert apart["delta_seg_series"]["diff"] > 0.25


def test_resolved_dt_is_below_the_friction_bound():
    cfg = RunConfig()
    m_t = cfg.mass_small / 7.0  # S-S, spin included
    assert math.isclose(crosscheck_plan.resolved_dt(cfg, 1.0), m_t / cfg.gamma_t)
    assert crosscheck_plan.resolved_dt(cfg, 0.5) < 2 * m_t / cfg.gamma_t


@needs_lammps
def test_single_contacts_match_the_pair_table(tmp_path):
    rows = contact_check.contact_check(RunConfig(), divisions=3000, workdir=tmp_path)
    assert len(rows) == 2 * 14 + 7
    worst = max(abs(r["rel_error"]) for r in rows)
    assert worst < contact_check.TOLERANCE, contact_check.print_table(rows)


@needs_lammps
def test_drum_start_agrees_with_bandsim(tmp_path, monkeypatch):
    cfg = RunConfig(drum_radius=0.048, drum_length=0.03, n_grains=250, seed=2)
    bed = lmpdrum.settle_bed(cfg)
    r = contact_check.start_check(bed, cfg, tmp_path)
    assert r["passed"], r
    # the check can fail: LAMMPS's drum turning the other way is caught
    orig = lmpdrum.render_deck
    monkeypatch.setattr(lmpdrum, "render_deck",
                        lambda *a, **k: orig(*a, **{**k, "rotation_rate": -cfg.rotation_rate}))
    assert not contact_check.start_check(bed, cfg, tmp_path)["passed"]
