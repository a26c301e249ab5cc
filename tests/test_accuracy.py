"""The speed-against-error study, on a reduced setting: `snakemake accuracy` end to end."""

import json

import matplotlib.image as mpimg
import pandas as pd
import pytest
import yaml

from bandsim import accuracy
from test_workflow import copy_workflow, finish, start

TINY = {
    "base": {"n_grains": 250, "drum_radius": 0.036, "drum_length": 0.04, "fill_fraction": 0.25,
             "revolutions": 0.4, "sample_every_rev": 0.1, "slice_width": 0.005},
    "dt_fractions": [10, 20],
    "reference": "ndt20",
    "shortcut_dt_fraction": 20,
    "skins_rs": [0.8],
    "stiffness_scales": [0.05],  # so soft that it must go unstable: reported, not dropped
    "seeds": [1, 2],
}


def test_accuracy_target_on_reduced_setting(tmp_path, monkeypatch):
    root = copy_workflow(tmp_path / "acc")
    cfg = root / "config" / "accuracy_tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    monkeypatch.setenv("BANDSIM_ACCURACY_CONFIG", str(cfg))
    rc, out = finish(start(["--cores", "2", "accuracy"], root), 600)
    assert rc == 0, out[-4000:]
    table = pd.read_csv(root / "results" / "accuracy" / "speed_vs_error.csv")
    assert list(table.setting) == ["ndt10", "ndt20", "ndt20_skin0.8", "ndt20_stiff0.05"]
    ok = table[table.status == "ok"]
    assert set(ok.setting) == {"ndt10", "ndt20", "ndt20_skin0.8"}
    assert (ok.wall_s_per_rev > 0).all() and (ok.particle_steps_per_s > 0).all()
    assert (table.n_seeds == 2).all()
    # the coarser step costs less per revolution and errs more at contact level
    r10, r20 = table.set_index("setting").loc["ndt10"], table.set_index("setting").loc["ndt20"]
    assert r10.e_rel_error > r20.e_rel_error and r10.contact_time_rel_error > r20.contact_time_rel_error
    assert r20.surface_angle_deg_diff == 0.0
    bad = table.set_index("setting").loc["ndt20_stiff0.05"]
    assert bad.status == "unstable" and bad.n_unstable == 2
    row = json.loads((root / "results" / "accuracy" / "drum" / "ndt20_stiff0.05_s1.json").read_text())
    assert row["status"] == "unstable" and "overlap" in row["error"]
    img = mpimg.imread(root / "results" / "accuracy" / "speed_vs_error.png")
    assert img.shape[0] > 300 and img[..., :3].std() > 0.01


def test_settings_and_summary_logic():
    acc = {"dt_fractions": [5, 60], "skins_rs": [0.2], "stiffness_scales": [4.0], "shortcut_dt_fraction": 30}
    names = [s.name for s in accuracy.settings_from_config(acc)]
    assert names == ["ndt5", "ndt60", "ndt30_skin0.2", "ndt30_stiff4"]
    s = accuracy.setting_by_name(acc, "ndt30_stiff4")
    assert s.overrides() == {"dt_fraction": 30.0, "stiffness_scale": 4.0}
    with pytest.raises(KeyError):
        accuracy.setting_by_name(acc, "ndt7")
    drum = pd.DataFrame([
        dict(setting="ndt60", seed=k, dt_fraction=60, stiffness_scale=1, skin_rs=None, status="ok",
             wall_s_per_rev=2.0, particle_steps_per_s=1e6, surface_angle_deg=30 + k,
             radial_segregation=0.1, delta_seg_mean=0.2) for k in (1, 2, 3)
    ] + [
        dict(setting="ndt5", seed=k, dt_fraction=5, stiffness_scale=1, skin_rs=None, status="ok",
             wall_s_per_rev=0.5, particle_steps_per_s=1e6, surface_angle_deg=32 + k,
             radial_segregation=0.1, delta_seg_mean=0.2) for k in (1, 2, 3)
    ])
    contact = pd.DataFrame([dict(setting="ndt60", e_rel_error=0.0), dict(setting="ndt5", e_rel_error=0.03)])
    out = accuracy.summarize(drum, contact, reference="ndt60").set_index("setting")
    assert out.loc["ndt5", "surface_angle_deg_diff"] == pytest.approx(2.0)
    # 95 % t interval of (1, 2, 3): t(0.975, 2) * 1 / sqrt(3) = 2.4841
    assert out.loc["ndt5", "surface_angle_deg_ci95"] == pytest.approx(2.4841, rel=1e-3)
