"""bandsim keep: a study's small run files under docs/data/ (snapshots dropped, rounds kept)."""
import json

import numpy as np
import xarray as xr

from bandsim.paper import keep


def _study(tmp_path):
    results = tmp_path / "results" / "s"
    run = results / "runs" / "L20cm_c0.50_s1"
    run.mkdir(parents=True)
    ds = xr.Dataset({"c_s": (("time", "z"), np.arange(6.0).reshape(3, 2)),
                     "snapshot_x": (("snapshot", "grain"), np.ones((2, 4)))}, attrs={"seed": 1})
    ds.to_netcdf(run / "cs.nc")
    (run / "metrics.json").write_text(json.dumps({"run_id": run.name}))
    (results / "summary").mkdir()
    (results / "summary" / "runs.csv").write_text("run_id\nL20cm_c0.50_s1\n")
    (results / "rounds").mkdir()
    (results / "rounds" / "round_0.yaml").write_text("round: 0\nruns: []\n")
    (results / "rounds" / "summary_0.csv").write_text("drum_length,contrast\n0.2,0.5\n")
    (results / "rounds" / "notes.txt").write_text("not a round file")
    return results


def test_keep_drops_snapshots_and_copies_summary_and_rounds(tmp_path):
    results = _study(tmp_path)
    assert keep.main(["kept", "--results", str(results), "--data", str(tmp_path / "data")]) == 0
    out = tmp_path / "data" / "kept"
    with xr.open_dataset(out / "L20cm_c0.50_s1.nc") as kept:
        assert list(kept.data_vars) == ["c_s"]
        np.testing.assert_array_equal(kept["c_s"].values, np.arange(6.0).reshape(3, 2))
        assert kept.attrs["kept_without"] == "snapshot_x"
        assert kept.attrs["seed"] == 1
    assert json.loads((out / "L20cm_c0.50_s1.metrics.json").read_text())["run_id"] == "L20cm_c0.50_s1"
    assert (out / "runs.csv").read_text() == "run_id\nL20cm_c0.50_s1\n"
    assert sorted(p.name for p in (out / "rounds").iterdir()) == ["round_0.yaml", "summary_0.csv"]
    assert not list(out.glob(".*.tmp")) and not list((out / "rounds").glob(".*.tmp"))


def test_keep_without_rounds_makes_no_rounds_folder(tmp_path):
    results = _study(tmp_path)
    for p in (results / "rounds").iterdir():
        p.unlink()
    keep.main(["kept", "--results", str(results), "--data", str(tmp_path / "data")])
    assert not (tmp_path / "data" / "kept" / "rounds").exists()


# ---- scripts/reuse_kept_runs.py: a kept run file seeds a study's run only if every parameter agrees ----

def _reuse_module():
    import importlib.util
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / "scripts" / "reuse_kept_runs.py"
    spec = importlib.util.spec_from_file_location("reuse_kept_runs", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _kept_file(path, cfg, **changes):
    attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in cfg.resolved.to_dict().items() if v is not None}
    attrs.update({"complete": 1, "engine_digest": "old", **changes})
    xr.Dataset({"c_s": ("z", np.zeros(3))}, attrs=attrs).to_netcdf(path)


def test_reuse_copies_only_runs_whose_every_parameter_agrees(tmp_path, capsys):
    import yaml
    from bandsim.params import RunConfig
    reuse = _reuse_module()
    cfg = RunConfig(drum_length=0.2, mu_ss=0.3, mu_ll=0.6, revolutions=28.0, seed=1)
    kept = tmp_path / "kept"
    kept.mkdir()
    for run_id, changes in [("L20cm_c0.50_s1", {}), ("L20cm_c0.50_s2", {"seed": 2}),
                            ("L20cm_c1.00_s1", {"mu_ss": 0.6}), ("L20cm_c2.00_s1", {"complete": 0})]:
        folder = tmp_path / "results" / "runs" / run_id
        folder.mkdir(parents=True)
        (folder / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict()))
        _kept_file(kept / f"{run_id}.nc", cfg, **changes)
    assert reuse.main(str(tmp_path / "results"), str(kept)) == 0
    out = capsys.readouterr().out
    runs = tmp_path / "results" / "runs"
    assert (runs / "L20cm_c0.50_s1" / "cs.nc").exists()
    assert (runs / "L20cm_c0.50_s1" / "cs.nc").stat().st_mtime >= (runs / "L20cm_c0.50_s1" / "config.yaml").stat().st_mtime
    for run_id, key in [("L20cm_c0.50_s2", "seed"), ("L20cm_c1.00_s1", "mu_ss"), ("L20cm_c2.00_s1", "complete")]:
        assert not (runs / run_id / "cs.nc").exists()
        assert f"{run_id}: not reused, differs in {key}" in out
    # a second pass leaves a run that has its cs.nc alone
    assert reuse.main(str(tmp_path / "results"), str(kept)) == 0
    assert ": reused" not in capsys.readouterr().out
