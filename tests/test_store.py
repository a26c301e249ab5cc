"""The run file, schema version 2: the new observables on constructed beds with known answers,
the CF conventions (checked with the IOOS compliance checker), attributes and atomic writes."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from bandsim.observe import axial_counts, cap_gap_counts, slice_radial_means, surface_angle
from bandsim.params import RunConfig
from bandsim.store import SAMPLED, make_dataset, write_netcdf


def test_surface_angle_of_a_tilted_bed():
    """A bed whose top layer lies on a plane tilted by 30 degrees gives 30 degrees to within the
    bins' width (the top of a bin is its highest grain, up to a bin off its centre), and the fit,
    made from correctly rounded sums (no BLAS kernel picked by the CPU), is np.polyfit's to 1e-12."""
    from bandsim.observe import _slope

    rng = np.random.default_rng(3)
    x = rng.uniform(-0.05, 0.05, 4000)
    depth = rng.uniform(0.0, 0.02, 4000)
    depth[:2000] = 0.0  # the top layer: about 40 grains per bin of 2 mm
    radius = np.full(4000, 2.4e-3)
    slope = np.tan(np.radians(30.0))
    pos = np.column_stack([x, slope * x - depth - radius, np.zeros(4000)])
    assert surface_angle(pos, radius, 0.002) == pytest.approx(30.0, abs=0.2)
    assert surface_angle(pos * [-1, 1, 1], radius, 0.002) == pytest.approx(-30.0, abs=0.2)  # falling towards +x
    for n in (3, 50, 400):
        xs, ys = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
        assert _slope(xs, ys) == pytest.approx(np.polyfit(xs, ys, 1)[0], rel=1e-12)


def test_slice_radial_means_about_each_slice_centroid():
    # slice 0: four small beads on a circle of radius 2 mm around (0.01, -0.03) and one large bead
    # 5 mm from that point (the large bead moves the centroid); slice 1: one large bead only
    edges = np.array([0.0, 0.01, 0.02])
    c = np.array([0.01, -0.03])
    small = [c + 2e-3 * np.array(d) for d in ((1, 0), (0, 1), (-1, 0), (0, -1))]
    pos = np.array([[*p, 0.005] for p in small] + [[c[0] + 5e-3, c[1], 0.004], [0.0, 0.0, 0.015]])
    species = np.array([0, 0, 0, 0, 1, 1])
    rs, rl = slice_radial_means(pos, species, edges)
    centroid = pos[:5, :2].mean(axis=0)
    expect_s = np.mean(np.hypot(*(pos[:4, :2] - centroid).T))
    assert rs[0] == pytest.approx(expect_s, rel=1e-12)
    assert rl[0] == pytest.approx(np.hypot(*(pos[4, :2] - centroid)), rel=1e-12)
    assert np.isnan(rs[1]) and rl[1] == 0.0  # no small bead there; a lone bead is its own centroid
    # the per-slice measure, not the whole bed's: shifting slice 1 sideways changes nothing in slice 0
    moved = pos.copy()
    moved[5, :2] += 0.02
    assert slice_radial_means(moved, species, edges)[0][0] == rs[0]


def test_cap_gap_counts_by_surface_gap():
    cfg = RunConfig(drum_length=0.1)
    gaps = cfg.cap_gap_edges()  # 16 bins of R_S / 4 = 0.6 mm
    rs, rl, length = cfg.r_small, cfg.resolved.r_large, cfg.drum_length
    z = np.array([rs + 0.1e-3,        # small, gap 0.1 mm at the left cap: bin 0
                  rs - 0.2e-3,        # small pressed into the left cap (g < 0): bin 0
                  rl + 0.7e-3,        # large, gap 0.7 mm at the left cap: bin 1
                  length - rl - 9.5e-3,  # large, gap 9.5 mm at the right cap: bin 15 (last, < 2 R_L)
                  length - rs - 9.7e-3,  # small, gap 9.7 mm > 2 R_L = 9.6 mm: not counted
                  0.05])              # the middle: nowhere
    radius = np.array([rs, rs, rl, rl, rs, rs])
    species = np.array([0, 0, 1, 1, 0, 0])
    cs, cl = cap_gap_counts(z, radius, species, length, gaps)
    assert cs.shape == cl.shape == (2, 16) and cs.dtype == np.int32
    assert cs[0, 0] == 2 and cs.sum() == 2
    assert cl[0, 1] == 1 and cl[1, 15] == 1 and cl.sum() == 2
    # counting by surface gap removes the excluded-volume bias: a small and a large bead touching
    # the cap both land in the first bin, though their centres are R_S and R_L away
    cs, cl = cap_gap_counts(np.array([rs, rl]), np.array([rs, rl]), np.array([0, 1]), length, gaps)
    assert cs[0, 0] == 1 and cl[0, 0] == 1


def test_axial_counts_and_radial_means_use_the_same_slices():
    rng = np.random.default_rng(3)
    cfg = RunConfig(drum_length=0.1, slice_width=0.01)
    edges = cfg.slice_edges()
    z = np.concatenate([rng.uniform(0, 0.1, 200), edges])  # exactly on every edge too
    pos = np.column_stack([rng.normal(size=z.size) * 0.01, rng.normal(size=z.size) * 0.01, z])
    species = rng.integers(0, 2, z.size)
    cs, cl = axial_counts(z, species, edges)
    rs, rl = slice_radial_means(pos, species, edges)
    assert np.isnan(rs).sum() == (cs == 0).sum() and np.isnan(rl).sum() == (cl == 0).sum()
    assert cs.sum() + cl.sum() == z.size


def _dataset(cfg: RunConfig, n_time=3, snapshots=True, **kw):
    edges, gaps = cfg.slice_edges(), cfg.cap_gap_edges()
    nz, ng = len(edges) - 1, len(gaps) - 1
    rng = np.random.default_rng(1)
    samples = dict(time=np.arange(n_time) * 0.2, rotation=np.arange(n_time) * 0.1,
                   cs=rng.integers(0, 9, (n_time, nz)), cl=rng.integers(0, 9, (n_time, nz)),
                   r_mean_s=np.where(rng.random((n_time, nz)) < 0.2, np.nan, 0.02),
                   r_mean_l=np.full((n_time, nz), 0.03), cap_cs=rng.integers(0, 5, (n_time, 2, ng)),
                   cap_cl=rng.integers(0, 5, (n_time, 2, ng)), kinetic_energy=np.ones(n_time),
                   radial_segregation=np.zeros(n_time), surface_angle=np.full(n_time, 30.0))
    snaps = None
    if snapshots:
        snaps = dict(time=[0.0, 0.4], rotation=[0.0, 0.2], position=rng.normal(size=(2, 5, 3)),
                     species=[1, 0, 0, 0, 0], radius=[cfg.resolved.r_large] + [cfg.r_small] * 4)
    extra = dict(n_small=4, n_large=1, dt=cfg.dt, steps=10, wall_time_s=1.0)
    return make_dataset(samples, 0.5 * (edges[1:] + edges[:-1]), 0.5 * (gaps[1:] + gaps[:-1]),
                        cfg.resolved.to_dict(), extra, snapshots=snaps, engine_digest="ab" * 32, z_edges=edges, **kw)


def test_dataset_follows_schema_2(tmp_path):
    cfg = RunConfig(drum_length=0.1, snapshot_revolutions=[0.0, 0.2], revolutions=0.2)
    path = write_netcdf(_dataset(cfg), tmp_path / "run.nc")
    with xr.open_dataset(path) as ds:
        assert ds.attrs["schema_version"] == 2 and ds.attrs["Conventions"].startswith("CF-")
        assert ds.attrs["complete"] == 1 and ds.attrs["stop_reason"] == "" and len(ds.attrs["engine_digest"]) == 64
        for name in SAMPLED:
            assert ds[name].dims[0] == "time" and ds[name].attrs["units"] and ds[name].attrs["long_name"]
        assert ds.cap_cs.dims == ("time", "cap", "gap") and ds.cap_cs.dtype == np.int32
        assert list(ds.cap.values) == [0, 1] and ds.gap.size == 16 and ds.gap.attrs["units"] == "m"
        assert ds.r_mean_s.dtype == np.float64 and np.isnan(ds.r_mean_s.values).any()  # NaN survives
        assert ds.snapshot_position.dims == ("snapshot", "grain", "xyz") and ds.snapshot_position.dtype == np.float32
        assert ds.grain_species.dtype == np.int8 and ds.grain_radius.dtype == np.float32
        assert list(ds.snapshot_rotation.values) == [0.0, 0.2]
        # the slice edges, as CF bounds of z (the one definition: RunConfig.slice_edges)
        assert ds.z.attrs["bounds"] == "z_bounds"
        np.testing.assert_array_equal(ds.z_bounds.values[:, 0], cfg.slice_edges()[:-1])
        np.testing.assert_array_equal(ds.z_bounds.values[:, 1], cfg.slice_edges()[1:])
        # missing values: absent attributes, JSON null in config_json (never the string "none")
        assert "checkpoint_every_rev" not in ds.attrs
        assert json.loads(ds.attrs["config_json"])["checkpoint_every_rev"] is None
        assert "none" not in [str(v).lower() for v in ds.attrs.values()]
        assert ds.attrs["caps_rotate"] == 1 and ds.attrs["friction_solver"] == "implicit"
        assert list(ds.attrs["snapshot_revolutions"]) == [0.0, 0.2]
        for name in list(ds.coords) + list(ds.data_vars):
            assert "long_name" in ds[name].attrs or name == "z_bounds", name
    no_snap = _dataset(RunConfig(drum_length=0.1), snapshots=False, complete=False, stop_reason="stopped")
    assert "snapshot" not in no_snap.dims and no_snap.attrs["complete"] == 0 and no_snap.attrs["stop_reason"] == "stopped"


def _cf_findings(path) -> list[str]:
    """Messages of the IOOS compliance checker's CF test (high and medium priority)."""
    import subprocess
    import sys
    from pathlib import Path

    checker = Path(sys.executable).with_name("compliance-checker")
    out = subprocess.run([str(checker), "--test=cf:1.10", "-f", "json", "-o", "-", str(path)],
                         capture_output=True, text=True, timeout=300)
    report = json.loads(out.stdout[out.stdout.index("{"):])["cf:1.10"]
    msgs = []
    for level in ("high_priorities", "medium_priorities"):
        for item in report[level]:
            msgs += [f"{item['name']}: {m}" for m in item["msgs"]]
    return msgs


# The one finding accepted, with its reason: CF's standard_name "time" needs units "<unit> since
# <epoch>", which names a calendar date; bandsim's time is seconds since rotation started (units
# "s"), and a "since" unit would make xarray decode it as dates.
ACCEPTED_CF = ("Coordinate variable 'time' should have standard_name='time'",)


def test_run_file_meets_the_cf_conventions(tmp_path):
    pytest.importorskip("compliance_checker")
    cfg = RunConfig(drum_length=0.1, snapshot_revolutions=[0.0, 0.2], revolutions=0.2)
    path = write_netcdf(_dataset(cfg), tmp_path / "run.nc")
    findings = [m for m in _cf_findings(path) if not any(a in m for a in ACCEPTED_CF)]
    assert not findings, findings


def test_cf_checker_finds_a_broken_file(tmp_path):
    """The check can fail: a variable without long_name (or standard_name) is reported."""
    pytest.importorskip("compliance_checker")
    ds = _dataset(RunConfig(drum_length=0.1), snapshots=False)
    del ds["cs"].attrs["long_name"]
    path = write_netcdf(ds, tmp_path / "bad.nc")
    assert any("variable cs" in m for m in _cf_findings(path))


def test_write_is_atomic(tmp_path, monkeypatch):
    ds = _dataset(RunConfig(drum_length=0.1), snapshots=False)
    target = tmp_path / "run.nc"

    def boom(self, *a, **k):
        raise OSError("disk gone")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(OSError):
        write_netcdf(ds, target)
    assert list(tmp_path.iterdir()) == []  # neither the file nor a temporary one
