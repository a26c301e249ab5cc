"""Checkpoints and exact resume: kills, SIGTERM, full disks, damaged or foreign checkpoints."""

import errno
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bandsim import checkpoint
from bandsim.cli import main
from bandsim.params import ConfigError, RunConfig

RUN = dict(n_grains=400, drum_length=0.05, revolutions=3.0, sample_every_rev=0.05,
           checkpoint_every_rev=0.25, seed=11)
DATA = ("cs", "cl", "kinetic_energy", "radial_segregation", "time", "rotation")


def _write_cfg(path, **changes):
    path.write_text(yaml.safe_dump({**RUN, **changes}))
    return path


def _run(cfg, out, *extra, wait=True):
    cmd = [sys.executable, "-m", "bandsim.cli", "run", str(cfg), "-o", str(out), *extra]
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _same_data(a, b):
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        for name in DATA:
            np.testing.assert_array_equal(x[name].values, y[name].values)
        assert x.attrs["config_json"] == y.attrs["config_json"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    cfg = _write_cfg(d / "run.yaml")
    r = _run(cfg, d / "ref.nc")
    assert r.returncode == 0, r.stderr
    assert not (d / "ref.nc.checkpoint").exists()  # cleaned up after success
    return d / "ref.nc"


def _wait_for_checkpoint(ckdir, proc, timeout=300):
    t0 = time.time()
    while not (ckdir / checkpoint.LATEST).exists():
        assert proc.poll() is None, proc.stderr.read()
        assert time.time() - t0 < timeout
        time.sleep(0.05)


def test_sigkill_at_random_point_then_resume_is_identical(tmp_path, reference):
    cfg = _write_cfg(tmp_path / "run.yaml")
    out = tmp_path / "out.nc"
    proc = _run(cfg, out, wait=False)
    _wait_for_checkpoint(tmp_path / "out.nc.checkpoint", proc)
    time.sleep(random.Random().uniform(0.0, 2.0))  # somewhere after the first checkpoint
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert not out.exists()
    r = _run(cfg, out)
    assert r.returncode == 0, r.stderr
    _same_data(out, reference)


def test_sigterm_checkpoints_exits_75_and_resumes_identically(tmp_path, reference):
    cfg = _write_cfg(tmp_path / "run.yaml")
    out = tmp_path / "out.nc"
    ckdir = tmp_path / "out.nc.checkpoint"
    proc = _run(cfg, out, wait=False)
    _wait_for_checkpoint(ckdir, proc)
    before = (ckdir / checkpoint.LATEST).stat().st_mtime_ns
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 75, err
    assert "interrupted by SIGTERM" in err and "run the same command again to resume" in err
    assert (ckdir / checkpoint.LATEST).stat().st_mtime_ns > before  # written at the signal
    assert not out.exists()
    r = _run(cfg, out)
    assert r.returncode == 0, r.stderr
    assert "resuming from" in r.stderr
    _same_data(out, reference)


def test_record_of_a_checkpoint_is_the_runs_samples_so_far(tmp_path, reference):
    """`bandsim record`: the samples held by a stopped run's checkpoint are the complete run's
    first samples, bit for bit, marked complete = 0; another config's checkpoint is refused (exit 5)."""
    cfg = _write_cfg(tmp_path / "run.yaml")
    out, ckdir, rec = tmp_path / "out.nc", tmp_path / "out.nc.checkpoint", tmp_path / "record.nc"
    proc = _run(cfg, out, wait=False)
    _wait_for_checkpoint(ckdir, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 75, err
    assert main(["record", str(cfg), str(ckdir), "-o", str(rec)]) == 0
    with xr.open_dataset(rec) as r, xr.open_dataset(reference) as ref:
        n = r.sizes["time"]
        assert 1 < n < ref.sizes["time"] and int(r.attrs["complete"]) == 0
        assert f"{float(r.rotation[-1]):.2f}" in r.attrs["stop_reason"]
        for name in DATA:
            np.testing.assert_array_equal(r[name].values, ref[name].isel(time=slice(0, n)).values)
    other = _write_cfg(tmp_path / "other.yaml", seed=12)
    assert main(["record", str(other), str(ckdir), "-o", str(tmp_path / "other.nc")]) == 5
    assert not (tmp_path / "other.nc").exists()


def test_full_disk_keeps_last_checkpoint_and_writes_no_output(tmp_path, monkeypatch, capsys):
    cfg = _write_cfg(tmp_path / "run.yaml")
    out = tmp_path / "out.nc"
    calls = {"n": 0}
    real = checkpoint._write_bytes

    def flaky(path, data):
        calls["n"] += 1
        if calls["n"] >= 3:  # the third checkpoint finds the disk full
            with open(path, "wb") as fh:
                fh.write(data[: len(data) // 3])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(path, data)

    monkeypatch.setattr(checkpoint, "_write_bytes", flaky)
    assert main(["run", str(cfg), "-o", str(out)]) == 5
    err = capsys.readouterr().err
    assert "No space left on device" in err and "is intact" in err
    assert not out.exists()
    ckdir = tmp_path / "out.nc.checkpoint"
    assert sorted(p.name for p in ckdir.iterdir()) == [checkpoint.LATEST, checkpoint.PREVIOUS]
    ck = checkpoint.load(ckdir, RunConfig.from_dict(RUN).config_hash())
    assert ck["meta"]["steps"] > 0  # the last good one loads


def _interrupted_run(tmp_path, cfg_path):
    """Leave a run with two checkpoints (latest and previous) in its directory."""
    out = tmp_path / "out.nc"
    proc = _run(cfg_path, out, wait=False)
    ckdir = tmp_path / "out.nc.checkpoint"
    t0 = time.time()
    while not (ckdir / checkpoint.PREVIOUS).exists():
        assert proc.poll() is None and time.time() - t0 < 300
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=120)
    return out, ckdir


@pytest.mark.parametrize("damage", ["truncate", "flip"])
def test_damaged_checkpoint_is_reported_and_previous_used(tmp_path, reference, damage):
    cfg = _write_cfg(tmp_path / "run.yaml")
    out, ckdir = _interrupted_run(tmp_path, cfg)
    latest = ckdir / checkpoint.LATEST
    data = bytearray(latest.read_bytes())
    if damage == "truncate":
        latest.write_bytes(bytes(data[: len(data) // 2]))
    else:
        data[len(data) // 2] ^= 0xFF
        latest.write_bytes(bytes(data))
    r = _run(cfg, out)
    assert r.returncode == 0, r.stderr
    assert ("truncated" in r.stderr) if damage == "truncate" else ("checksum" in r.stderr)
    assert "trying the previous checkpoint" in r.stderr
    _same_data(out, reference)


def test_checkpoint_of_another_config_is_refused_unless_fresh(tmp_path, reference):
    cfg = _write_cfg(tmp_path / "run.yaml")
    out, ckdir = _interrupted_run(tmp_path, cfg)
    other = _write_cfg(tmp_path / "run.yaml", mu_ss=0.3)
    r = _run(other, out)
    assert r.returncode == 5
    assert "different configuration" in r.stderr and "--fresh" in r.stderr
    assert not out.exists()
    r = _run(_write_cfg(tmp_path / "run.yaml"), out, "--fresh")
    assert r.returncode == 0, r.stderr
    assert "resuming" not in r.stderr
    _same_data(out, reference)


def test_checkpoint_cadence_changes_no_bit(tmp_path):
    """checkpoint_every_rev is out of the config hash: it must not change a bit, the clock included."""
    import bandsim

    run = dict(n_grains=300, drum_length=0.04, revolutions=0.3, sample_every_rev=0.05, seed=2)
    plain = bandsim.simulate(run)
    for every in (0.011, 0.033, 0.07):  # checkpoints that once split chunks (and the clock's sums)
        ckpt = bandsim.simulate(dict(run, checkpoint_every_rev=every), checkpoint_dir=tmp_path / f"ck{every}")
        for name in DATA:
            np.testing.assert_array_equal(plain[name].values, ckpt[name].values)
        assert (tmp_path / f"ck{every}" / checkpoint.LATEST).exists()


# ---- the state of a System is all a resume needs ------------------------------------------------------
@pytest.fixture(scope="module")
def rotating():
    from bandsim.runner import prepare

    cfg = RunConfig.from_dict(dict(n_grains=300, drum_length=0.04, seed=4))
    system = prepare(cfg)
    system.omega_drum = cfg.omega_drum
    system.run(1500)
    return cfg, system


def test_every_array_of_a_system_is_state_or_declared_work(rotating):
    """Fails when an array is added to System without saying whether the next step reads it."""
    from bandsim.system import System

    _, system = rotating
    arrays = {k for k, v in vars(system).items() if isinstance(v, np.ndarray)}
    state, work = set(System.STATE_ARRAYS), set(System.WORK_ARRAYS)
    assert not state & work, state & work
    assert arrays - state - work == set(), ("add these arrays to System.STATE_ARRAYS (the next step reads "
                                            "them) or System.WORK_ARRAYS (refilled before use, or constants)")
    assert state | work <= arrays, (state | work) - arrays


def test_state_alone_continues_the_run_bit_for_bit(rotating):
    """A fresh System of the same config given only state() continues exactly as the original:
    an array the next step reads but left out of STATE_ARRAYS (e.g. declared a work array) fails."""
    import copy

    from bandsim.system import System

    cfg, a = rotating
    state = copy.deepcopy(a.state())
    if hasattr(System, "from_state"):
        b = System.from_state(cfg, state)
    else:
        b = System(cfg, state["pos"], state["radius"], state["species"])
        b.load_state(state)
    b.omega_drum = a.omega_drum
    for s in (a, b):
        s.run(3000)
    np.testing.assert_array_equal(a.by_id(a.pos), b.by_id(b.pos))
    assert (a.time, a.steps, a.kinetic_energy()) == (b.time, b.steps, b.kinetic_energy())


# ---- a run the engine stops keeps what it computed, and resumes ------------------------------------
# A faster drum (1.5 rev/s): its avalanches overlap clearly more than the settling bed does, so a
# bound between the two stops the rotating run, not the fill.
STOP_RUN = dict(n_grains=400, drum_length=0.05, revolutions=1.5, sample_every_rev=0.05,
                checkpoint_every_rev=0.25, seed=11, rotation_rate=1.5)


def test_stopped_run_keeps_its_samples_and_resumes_with_a_relaxed_bound(tmp_path):
    from bandsim.runner import prepare

    cfg = tmp_path / "run.yaml"
    cfg.write_text(yaml.safe_dump(STOP_RUN))
    ref = tmp_path / "ref.nc"
    r = _run(cfg, ref)
    assert r.returncode == 0, r.stderr
    with xr.open_dataset(ref) as x:
        worst = float(x.attrs["worst_overlap"])
    settled = prepare(RunConfig.from_dict(STOP_RUN)).worst_overlap
    assert worst > settled + 0.05, "choose a run whose rotation overlaps more than its fill"
    bound = 0.5 * (settled + worst)

    out = tmp_path / "out.nc"
    r = _run(cfg, out, "--max-overlap", f"{bound:.4f}")
    assert r.returncode == 3, r.stderr
    partial = tmp_path / "out.partial.nc"
    assert not out.exists() and partial.exists()  # never at the output path
    ckdir = tmp_path / "out.nc.checkpoint"
    assert (ckdir / checkpoint.LATEST).exists()  # the last periodic checkpoint is kept
    assert "overlap beyond max_overlap" in r.stderr and "Nothing computed is lost" in r.stderr
    assert str(partial) in r.stderr and "raise max_overlap" in r.stderr
    assert "run the same command again" in r.stderr and "resumes from the checkpoint at revolution" in r.stderr
    with xr.open_dataset(partial) as p, xr.open_dataset(ref) as x:
        assert p.attrs["complete"] == 0 and "max_overlap" in p.attrs["stop_reason"]
        assert x.attrs["complete"] == 1 and x.attrs["stop_reason"] == ""
        n = p.sizes["time"]
        assert 1 < n < x.sizes["time"]
        for name in DATA + ("r_mean_s", "cap_cs"):  # the samples so far, bit for bit
            np.testing.assert_array_equal(p[name].values, x[name].values[:n])

    # max_overlap changes no result bit: the same command without the tight bound resumes from
    # the checkpoint and ends with the reference's numbers
    r = _run(cfg, out)
    assert r.returncode == 0, r.stderr
    assert "resuming from" in r.stderr
    _same_data(out, ref)
    assert not partial.exists() and not ckdir.exists()


# ---- config fuzzing ------------------------------------------------------------------------
VALID = dict(n_grains=500, drum_length=0.05, revolutions=1.0, mu_ss=0.3, seed=2)
KEYS = sorted(RunConfig.__dataclass_fields__) + ["drum_lenght", "mu", ""]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
                   st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=2), st.integers(), max_size=1))


@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=4), st.lists(st.sampled_from(sorted(VALID)), max_size=2))
def test_mutated_configs_validate_cleanly(changes, removed):
    """Derandomized for a stable CI; an earlier random run found gamma0 values that overdamp a
    contact and were only caught after validation (now a ConfigError naming gamma0)."""
    data = {k: v for k, v in VALID.items() if k not in removed}
    data.update(changes)
    try:
        cfg = RunConfig.from_dict(data)
    except ConfigError as exc:
        msg = str(exc)
        assert msg and "Traceback" not in msg
        return
    # a config that validates must give finite derived constants
    assert cfg.dt > 0 and np.isfinite(cfg.dt)
    assert cfg.n_small >= 1 and cfg.n_large >= 1
    assert all(np.isfinite(p["e"]) for p in cfg.pair_table().values())
