"""Hard cases: a run that becomes unphysical stops with an error naming grain, step and cause,
and leaves nothing at the output path."""

import subprocess
import sys

import numpy as np
import pytest

from bandsim.params import SPECIES_SMALL, RunConfig
from bandsim.system import SimulationError, System


def _one_grain(pos, vel, **kw):
    cfg = RunConfig()
    return System(cfg, np.array([pos]), [cfg.r_small], [SPECIES_SMALL],
                  drum_radius=0.05, drum_length=0.05, vel=np.array([vel]), **kw)


def test_nan_stops_the_run_naming_grain_and_step():
    s = _one_grain([0.0, 0.0, 0.02], [0.0, 0.0, 0.0])
    s.run(10)
    s.vel[0, 1] = np.nan
    with pytest.raises(SimulationError, match=r"step 1\d.*grain 0.*NaN") as err:
        s.run(10)
    assert err.value.cause is SimulationError.Cause.NON_FINITE


def test_grain_leaving_the_drum_stops_the_run():
    # 500 m/s crosses the end cap within one step: no contact can stop it
    s = _one_grain([0.0, 0.0, 0.045], [0.0, 0.0, 500.0], gravity=(0.0, 0.0, 0.0))
    with pytest.raises(SimulationError, match=r"step 1,.*grain 0.*left the drum") as err:
        s.run(5)
    assert err.value.cause is SimulationError.Cause.ESCAPED


def test_overlap_beyond_bound_stops_the_run():
    # 3 m/s onto the cylinder wall overlaps by ~45 % of R_S, beyond max_overlap = 0.3
    s = _one_grain([0.0, -0.05 + 0.0025, 0.02], [0.0, -3.0, 0.0], gravity=(0.0, 0.0, 0.0), max_overlap=0.3)
    with pytest.raises(SimulationError, match=r"grain 0 .*overlap beyond max_overlap = 0.3") as err:
        s.run(200)
    assert err.value.cause is SimulationError.Cause.OVERLAP
    assert 0.3 < s.block_max_overlap.max() < 0.4


def test_unphysical_run_from_cli_exits_3_and_writes_nothing(tmp_path):
    # k0 reduced 100-fold: the settling bed overlaps far beyond the bound
    cfg = tmp_path / "soft.yaml"
    cfg.write_text("n_grains: 300\ndrum_length: 0.04\nk0: 4.0\ndt_fraction: 30\nrevolutions: 0.1\n")
    out = tmp_path / "out.nc"
    r = subprocess.run([sys.executable, "-m", "bandsim.cli", "run", str(cfg), "-o", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 3, r.stderr
    assert "overlap beyond max_overlap" in r.stderr and "grain" in r.stderr and "step" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["soft.yaml"]


def test_time_step_above_stability_limit_is_refused():
    from bandsim.params import ConfigError

    with pytest.raises(ConfigError, match=r"dt_fraction = 2.0 gives dt = .* above the stability limit; allowed: dt_fraction >= 5"):
        RunConfig(dt_fraction=2.0).validate()


def test_threads_beyond_numba_limit_is_refused():
    import numba

    s = _one_grain([0.0, 0.0, 0.02], [0.0, 0.0, 0.0], threads=numba.config.NUMBA_NUM_THREADS + 1)
    with pytest.raises(ValueError, match="threads"):
        s.run(1)
