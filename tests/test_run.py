"""A whole run: the netCDF schema of docs/schema.md, and reproducibility."""

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import bandsim
from bandsim.params import RunConfig

TINY = dict(n_grains=400, drum_length=0.05, revolutions=0.2, sample_every_rev=0.05)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """bandsim run on a small config: about 2,000 grains, 2 revolutions (the issue's check)."""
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
    assert set(ds.dims) == {"time", "z"}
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
