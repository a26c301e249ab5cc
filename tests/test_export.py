"""`bandsim export` read back by the viewers' own readers, and the 3-D view of the drum.

1. a run file with particle snapshots (a small constructed bed: three still bands, two snapshots,
   written by bandsim.store as a run is) exported to a LAMMPS dump is read by OVITO's own Python
   module (``ovito``): the grain count, positions (to 1e-6 m), radii and named types (S, L), ids
   and frames equal the run file's; the .vtu and the .pvd time series are read by meshio the same way;
2. a run without snapshots, an unknown suffix or a snapshot out of range: exit 2, a message naming
   what to change, nothing written;
3. the 3-D view: OVITO's ray tracer puts each grain where it is and in its species' colour (skipped
   where OVITO cannot render: it needs a Vulkan loader, Debian's libvulkan1 and mesa-vulkan-drivers),
   and the matplotlib figure is drawn either way.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import xarray as xr

from bandsim import cli, render, synthetic
from bandsim.analysis.merging import snapshot_bands
from bandsim.analysis.segregation import slice_edges
from bandsim.plots import LARGE_COLOUR, SMALL_COLOUR, plot_drum_3d
from bandsim.store import write_netcdf

POSITION_TOL_M = 1e-6


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """A run file with two snapshots (4 and 5 rev) of 300 small and 60 large grains in an 8 cm drum
    (bands L S L: the small beads between 2 and 6 cm), and its Dataset as read back."""
    ds = synthetic.core_snapshots(bounds=(0.0, 0.02, 0.06, 0.08), n_small=300, n_large=60, snapshot_rotation=(4.0, 5.0),
                                  drum_length=0.08, n_slices=8, seed=3)
    path = write_netcdf(ds, tmp_path_factory.mktemp("export") / "run.nc")
    with xr.open_dataset(path) as back:
        return path, back.load()


def _export(run, out, *extra) -> int:
    return cli.main(["export", str(run), "-o", str(out), *extra])


def _snapshot(ds, k):
    return ds["snapshot_position"].isel(snapshot=k).transpose("grain", "xyz").values.astype(float)


def _species_names(ds):
    return np.array(["S", "L"])[ds["grain_species"].values.astype(int)]


# ---- 1. the viewers read what the run file holds -------------------------------------------------
def test_ovito_reads_the_dump_as_the_run_file_holds_it(run_file, tmp_path):
    ovito_io = pytest.importorskip("ovito.io", reason="OVITO's Python module (pip install ovito) is not installed")
    run, ds = run_file
    out = tmp_path / "last.dump"
    assert _export(run, out) == 0
    data = ovito_io.import_file(str(out)).compute()
    particles = data.particles
    assert particles.count == ds.sizes["grain"] == 360
    assert np.abs(particles.positions[...] - _snapshot(ds, 1)).max() < POSITION_TOL_M  # the last snapshot
    assert np.allclose(particles["Radius"][...], ds["grain_radius"].values, rtol=1e-6, atol=0)
    names = {t.id: t.name for t in particles.particle_types.types}
    assert sorted(names.values()) == ["L", "S"]
    assert np.array_equal([names[t] for t in particles.particle_types[...]], _species_names(ds))
    assert np.array_equal(particles["Particle Identifier"][...], np.arange(360))


def test_ovito_reads_every_snapshot_as_a_frame_with_its_band(run_file, tmp_path):
    ovito_io = pytest.importorskip("ovito.io", reason="OVITO's Python module (pip install ovito) is not installed")
    run, ds = run_file
    out = tmp_path / "all.dump"
    assert _export(run, out, "--all", "--bands") == 0
    pipeline = ovito_io.import_file(str(out))
    assert pipeline.num_frames == 2
    edges = slice_edges(ds["z"].values, float(ds.attrs["drum_length"]))
    for k in range(2):
        particles = pipeline.compute(k).particles
        pos = particles.positions[...]
        assert np.abs(pos - _snapshot(ds, k)).max() < POSITION_TOL_M
        band = np.asarray(particles["band"][...]).astype(int)
        found, _, _ = snapshot_bands(ds, k)
        assert [sp for sp, _, _ in found] == ["L", "S", "L"]  # the constructed bed's bands
        for b, (_, start, stop) in enumerate(found):  # each grain's band is the one its centre lies in
            inside = (pos[:, 2] >= edges[start]) & (pos[:, 2] < edges[stop])
            assert np.array_equal(band == b, inside), (k, b)


def test_meshio_reads_the_vtu_as_the_run_file_holds_it(run_file, tmp_path):
    meshio = pytest.importorskip("meshio", reason="meshio is not installed (the test extra)")
    run, ds = run_file
    out = tmp_path / "first.vtu"
    assert _export(run, out, "--snapshot", "0") == 0
    mesh = meshio.read(out)
    assert mesh.points.shape == (360, 3) and np.abs(mesh.points - _snapshot(ds, 0)).max() < POSITION_TOL_M
    assert [(c.type, len(c.data)) for c in mesh.cells] == [("vertex", 360)]  # one point per grain
    pd = {k: np.ravel(v) for k, v in mesh.point_data.items()}
    assert set(pd) == {"radius", "species", "id"}
    assert np.array_equal(pd["radius"], ds["grain_radius"].values.astype(float))
    assert np.array_equal(pd["species"], ds["grain_species"].values) and np.array_equal(pd["id"], np.arange(360))


def test_pvd_lists_every_snapshot_at_its_time(run_file, tmp_path):
    meshio = pytest.importorskip("meshio", reason="meshio is not installed (the test extra)")
    run, ds = run_file
    out = tmp_path / "series" / "run.pvd"
    assert _export(run, out) == 0
    entries = ET.parse(out).getroot().findall("./Collection/DataSet")
    assert [e.get("file") for e in entries] == ["run_0000.vtu", "run_0001.vtu"]
    assert np.allclose([float(e.get("timestep")) for e in entries], ds["snapshot_time"].values, rtol=1e-12)
    for k, entry in enumerate(entries):
        mesh = meshio.read(out.parent / entry.get("file"))
        assert np.abs(mesh.points - _snapshot(ds, k)).max() < POSITION_TOL_M
    assert sorted(p.name for p in out.parent.iterdir()) == ["run.pvd", "run_0000.vtu", "run_0001.vtu"]


# ---- 2. bad input ---------------------------------------------------------------------------------
def test_a_run_without_snapshots_is_refused_and_nothing_is_written(tmp_path, capsys):
    ds = synthetic.to_v2(synthetic.make_dataset(np.full((3, 8), 10), np.full((3, 8), 5), np.array([0.0, 1.0, 2.0])))
    run = write_netcdf(ds, tmp_path / "plain.nc")
    out = tmp_path / "out"
    out.mkdir()
    for name in ("a.dump", "a.vtu", "a.pvd"):
        assert _export(run, out / name) == 2
        err = capsys.readouterr().err
        assert "holds no particle snapshots" in err and "snapshot_revolutions" in err and "plain.nc" in err
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("name, extra, words", [
    ("a.xyz", [], ["'.xyz'", "allowed: .vtu, .pvd, .dump"]),
    ("a.vtu", ["--snapshot", "2"], ["snapshot = 2", "allowed: 0 to 1"]),
    ("a.vtu", ["--all"], ["a .vtu file holds one snapshot", ".pvd"]),
])
def test_bad_export_arguments_exit_2_and_write_nothing(run_file, tmp_path, capsys, name, extra, words):
    run, _ = run_file
    assert _export(run, tmp_path / name, *extra) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert list(tmp_path.iterdir()) == []


# ---- 3. the 3-D view ------------------------------------------------------------------------------
def _hue(rgb):
    """'S' where red dominates (orange), 'L' where blue does, '-' for white (background)."""
    r, _, b = rgb
    return "-" if min(rgb) > 0.9 else ("S" if r > b else "L")


def test_ovito_renders_each_grain_where_it_is_in_its_colour():
    """Two grains: a large one at x = +2 cm, z = 2 cm and a small one at x = -2 cm, z = 6 cm (y = 0,
    drum 8 cm long, radius 3.6 cm). Along the axis (x across) the large one is right of centre, the
    small left; from the side (z across) the large one is left; the corners are background."""
    pos = np.array([[0.02, 0.0, 0.02], [-0.02, 0.0, 0.06]])
    rects = {"axis": (-0.04, 0.04, -0.04, 0.04), "side": (-0.005, 0.085, -0.04, 0.04)}
    try:
        images = render.ovito_views(pos, [0.0048, 0.0024], [1, 0], rects, colours=(SMALL_COLOUR, LARGE_COLOUR),
                                    height_px=160, antialiasing_samples=1)
    except render.RendererUnavailable as exc:
        pytest.skip(str(exc))
    for view, (u, v) in (("axis", (0, 1)), ("side", (2, 1))):
        img = images[view]
        u0, u1, v0, v1 = rects[view]
        h, w = img.shape[:2]
        assert h == 160 and abs(w - 160 * (u1 - u0) / (v1 - v0)) <= 1
        for (grain, species) in ((0, "L"), (1, "S")):
            col = int((pos[grain, u] - u0) / (u1 - u0) * w)
            row = int((v1 - pos[grain, v]) / (v1 - v0) * h)  # image rows run downwards
            assert _hue(img[row, col]) == species, (view, grain, img[row, col])
        assert _hue(img[2, 2]) == _hue(img[-3, -3]) == "-"


@pytest.mark.parametrize("renderer", ["auto", "matplotlib"])
def test_drum_view_figure_is_drawn(run_file, tmp_path, renderer):
    import matplotlib.image as mpimg

    _, ds = run_file
    res = plot_drum_3d(ds, tmp_path / "drum.png", renderer=renderer, height_px=200)
    assert res["snapshot_rotation"] == 5.0
    assert res["renderer"] == "matplotlib" if renderer == "matplotlib" else res["renderer"].startswith(
        ("OVITO", "matplotlib"))
    image = mpimg.imread(tmp_path / "drum.png")
    assert min(image.shape[:2]) > 200 and image[..., :3].std() > 0.01
