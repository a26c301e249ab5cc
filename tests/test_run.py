"""A whole run: the netCDF schema of docs/schema.md, and reproducibility."""

import io
import json
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

import bandsim
from bandsim.params import RunConfig

TINY = dict(n_grains=400, drum_length=0.05, revolutions=0.2, sample_every_rev=0.05)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """bandsim run on a small config: about 2,000 grains, 2 revolutions (the command-line check)."""
    d = tmp_path_factory.mktemp("run")
    cfg = d / "small.yaml"
    cfg.write_text("n_grains: 2000\ndrum_length: 0.08\nrevolutions: 2\nseed: 3\n")
    out = d / "small.nc"
    subprocess.run([sys.executable, "-m", "bandsim.cli", "run", str(cfg), "-o", str(out)],
                   check=True, timeout=900)
    with xr.open_dataset(out) as ds:
        return ds.load()


def test_run_file_follows_schema(small_run):
    ds = small_run
    assert set(ds.dims) == {"time", "z", "cap", "gap", "nv"}  # schema 2: cap gaps, z bounds
    assert ds.cs.dims == ("time", "z") and ds.cl.dims == ("time", "z")
    assert ds.cs.dtype == np.int32
    for name, unit in [("time", "s"), ("rotation", "1"), ("z", "m"), ("cs", "1"), ("cl", "1"),
                       ("kinetic_energy", "J"), ("radial_segregation", "1")]:
        assert ds[name].attrs["units"] == unit
    assert ds.rotation.values[-1] == pytest.approx(2.0, abs=1e-3)
    assert len(ds.time) == 21  # every 0.1 revolution, from 0
    # every grain counted in every sample
    assert (ds.cs.sum("z") == ds.attrs["n_small"]).all() and (ds.cl.sum("z") == ds.attrs["n_large"]).all()
    assert ds.attrs["n_small"] + ds.attrs["n_large"] == 2000
    # slices of 2 R_L over the drum length
    assert ds.z.values[1] - ds.z.values[0] == pytest.approx(2 * 4.8e-3, rel=0.05)
    cfg = json.loads(ds.attrs["config_json"])
    assert cfg["seed"] == 3 and ds.attrs["seed"] == 3 and cfg["mu_sl"] == 0.5
    for key in ("bandsim_version", "dt", "wall_time_s", "particle_steps_per_s", "drum_length",
                "rotation_rate", "collision_time"):
        assert key in ds.attrs
    assert ds.attrs["bandsim_version"] == bandsim.__version__
    assert np.isfinite(ds.kinetic_energy).all() and (ds.kinetic_energy > 0).all()


def test_run_file_schema_2(small_run):
    from bandsim.provenance import engine_digest

    ds = small_run
    assert ds.attrs["schema_version"] == 2 and ds.attrs["complete"] == 1 and ds.attrs["stop_reason"] == ""
    assert ds.attrs["engine_digest"] == engine_digest()
    assert ds.r_mean_s.dims == ("time", "z") and ds.cap_cl.dims == ("time", "cap", "gap")
    # every slice of this 8 cm drum holds both species: finite means, inside the drum
    assert np.isfinite(ds.r_mean_s).all() and np.isfinite(ds.r_mean_l).all()
    assert (ds.r_mean_s > 0).all() and (ds.r_mean_l < ds.attrs["drum_radius"]).all()
    # the cap counts are a subset of the beads: at most every bead, and some touch each cap
    assert (ds.cap_cs.sum(("cap", "gap")) <= ds.attrs["n_small"]).all()
    assert (ds.cap_cs.isel(gap=0).sum("cap") > 0).all()
    assert "snapshot" not in ds.dims  # only runs that ask for snapshots pay for them


def test_snapshots_by_grain_id_at_the_nearest_sample():
    from bandsim.fill import rain

    ds = bandsim.simulate(dict(TINY, seed=5, snapshot_revolutions=[0.0, 0.12, 0.2]))
    # 0.12 rev is nearest the sample at 0.1 rev (samples every 0.05)
    assert ds.snapshot_rotation.values == pytest.approx([0.0, 0.1, 0.2], abs=1e-3)
    for k, rot in enumerate(ds.snapshot_rotation.values):
        i = int(np.argmin(abs(ds.rotation.values - rot)))
        z = ds.snapshot_position.values[k, :, 2]
        cs = np.histogram(np.clip(z[ds.grain_species.values == 0], 0, 0.05), bins=len(ds.z), range=(0, 0.05))[0]
        np.testing.assert_array_equal(cs, ds.cs.values[i])  # the same grains as the counts
    cfg = RunConfig.from_dict(dict(TINY, seed=5))
    _, radius, species = rain(cfg, np.random.default_rng(5))
    np.testing.assert_array_equal(ds.grain_species.values, species)  # grain id = fill order
    np.testing.assert_allclose(ds.grain_radius.values, radius, rtol=1e-6)
    moved = np.linalg.norm(ds.snapshot_position.values[2] - ds.snapshot_position.values[0], axis=1)
    assert moved.max() > 1e-3  # the drum turned the bed between the first and last snapshots


def test_only_configuration_and_argument_errors_exit_2(tmp_path, monkeypatch):
    from bandsim import cli, runner

    cfg = tmp_path / "ok.yaml"
    cfg.write_text("n_grains: 300\ndrum_length: 0.04\n")
    assert cli.main(["run", str(cfg), "-o", str(tmp_path / "out.txt")]) == 2  # argument error
    assert cli.main(["run", str(tmp_path / "missing.yaml"), "-o", str(tmp_path / "o.nc")]) == 2

    def numerical_bug(*args, **kwargs):
        raise ValueError("math domain error")

    monkeypatch.setattr(runner, "run_to_file", numerical_bug)
    with pytest.raises(ValueError, match="math domain"):  # a bug shows its traceback, not exit 2
        cli.main(["run", str(cfg), "-o", str(tmp_path / "o.nc")])


def test_a_run_off_a_terminal_writes_progress_lines(monkeypatch, capsys):
    """stderr captured (not a terminal, as in a study job's log): lines of revolution done/total,
    particle-steps/s and the time left, here every 0.1 revolution (the minute rule set to 0 s)."""
    from bandsim import runner

    monkeypatch.setattr(runner, "PROGRESS_EVERY_REV", 0.1)
    monkeypatch.setattr(runner, "PROGRESS_EVERY_S", 0.0)
    bandsim.simulate(dict(TINY, seed=5))
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("bandsim: revolution")]
    assert [ln.split(",")[0] for ln in lines] == ["bandsim: revolution 0.1/0.2", "bandsim: revolution 0.2/0.2"]
    assert float(re.search(r", (\S+) particle-steps/s, ETA ", lines[0]).group(1)) > 0
    assert lines[-1].endswith("ETA 0 s")


def test_progress_lines_every_revolution_or_minute_whichever_is_rarer(capsys):
    from bandsim import runner

    cfg = RunConfig.from_dict(dict(TINY, revolutions=3.0, sample_every_rev=0.5))
    now, system = [0.0], SimpleNamespace(steps=0, radius=np.zeros(1000))
    hook = runner.ProgressLines(cfg, system, total_steps=3000, clock=lambda: now[0])  # 1000 steps a revolution

    def at(steps, seconds):
        system.steps, now[0] = steps, seconds
        hook.after_chunk(system, None, 3000)
        return capsys.readouterr().err

    assert at(1000, 30.0) == ""  # a revolution in 30 s: the minute is rarer
    assert at(1200, 61.0) == "bandsim: revolution 1.2/3.0, 1.97e+04 particle-steps/s, ETA 1.5 min\n"
    assert at(1500, 400.0) == ""  # minutes later, but not a revolution since the last line
    assert at(2200, 430.0) == "bandsim: revolution 2.2/3.0, 5.12e+03 particle-steps/s, ETA 2.6 min\n"


def test_a_terminal_gets_the_bar(monkeypatch):
    from bandsim import runner
    from bandsim.recorder import Recorder

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stderr", Terminal())
    cfg = RunConfig.from_dict(TINY)
    system = SimpleNamespace(steps=0, radius=np.zeros(10))
    recorder = Recorder(cfg)
    hooks = runner.progress_hooks(cfg, system, recorder, 100, None)
    assert [type(h) for h in hooks] == [runner.ProgressBar]
    hooks[0].close()
    assert runner.progress_hooks(cfg, system, recorder, 100, False) == []


def test_the_advice_on_a_stop_follows_its_cause_not_its_message():
    from bandsim.runner import RunStopped, describe_stop
    from bandsim.system import SimulationError

    partial = xr.Dataset(coords={"rotation": ("time", [0.0, 0.05])})
    message = "step 9: grain 3: a non-finite (NaN) position (max_overlap = 0.3 played no part)"
    for cause, advice in ((SimulationError.Cause.OVERLAP, "raise max_overlap"),
                          (SimulationError.Cause.NON_FINITE, "lower dt")):
        stop = RunStopped(SimulationError(message, cause), partial, worst_overlap=0.35, bound=0.3)
        stop.partial_path = "out.partial.nc"
        assert stop.cause is cause and advice in describe_stop(stop)
    assert "max_overlap: 0.44" in describe_stop(RunStopped(SimulationError(message, SimulationError.Cause.OVERLAP),
                                                           partial, worst_overlap=0.35, bound=0.3))


def test_same_seed_same_threads_same_bits():
    a = bandsim.simulate(dict(TINY, seed=5))
    b = bandsim.simulate(dict(TINY, seed=5))
    np.testing.assert_array_equal(a.cs.values, b.cs.values)
    np.testing.assert_array_equal(a.kinetic_energy.values, b.kinetic_energy.values)


def test_two_threads_are_deterministic_too():
    a = bandsim.simulate(dict(TINY, seed=5, threads=2))
    b = bandsim.simulate(dict(TINY, seed=5, threads=2))
    np.testing.assert_array_equal(a.kinetic_energy.values, b.kinetic_energy.values)
    np.testing.assert_array_equal(a.radial_segregation.values, b.radial_segregation.values)


def test_different_seeds_give_different_fillings():
    from bandsim.fill import rain

    cfg = RunConfig.from_dict(TINY)
    p1, _, _ = rain(cfg, np.random.default_rng(1))
    p2, _, _ = rain(cfg, np.random.default_rng(2))
    assert not np.allclose(p1, p2)
    a = bandsim.simulate(dict(TINY, seed=1))
    b = bandsim.simulate(dict(TINY, seed=2))
    assert not np.array_equal(a.kinetic_energy.values, b.kinetic_energy.values)
