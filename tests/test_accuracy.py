"""The speed-against-error study, on a reduced setting: `snakemake accuracy` end to end."""

import json

import matplotlib.image as mpimg
import numpy as np
import pandas as pd
import pytest
import yaml
from wfhelpers import NEEDS_SNAKEMAKE, copy_workflow, finish, start

from bandsim import accuracy

TINY = {
    "name": "tiny",  # results/accuracy/tiny/
    "base": {"n_grains": 250, "drum_radius": 0.036, "drum_length": 0.04, "fill_fraction": 0.25,
             "revolutions": 0.4, "sample_every_rev": 0.1, "slice_width": 0.005,
             "max_overlap": 0.3},  # a fixed bound, which the softest setting exceeds
    "dt_fractions": [10, 20],
    "reference": "ndt20",
    "shortcut_dt_fraction": 20,
    "skins_rs": [0.8],
    "stiffness_scales": [0.05],  # so soft that it must go unstable: reported, not dropped
    "seeds": [1, 2],
}


@pytest.mark.slow  # ~100 s on 2 cores: the accuracy workflow end to end (pytest -m slow tests/test_accuracy.py)
@NEEDS_SNAKEMAKE
def test_accuracy_target_on_reduced_setting(tmp_path):
    root = copy_workflow(tmp_path / "acc")
    cfg = root / "config" / "accuracy_tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY))
    rc, out = finish(start(["accuracy", "--cores", "2", "--config", "accuracy=config/accuracy_tiny.yaml"], root), 600)
    assert rc == 0, out[-4000:]
    out_dir = root / "results" / "accuracy" / "tiny"
    table = pd.read_csv(out_dir / "speed_vs_error.csv")
    assert list(table.setting) == ["ndt10", "ndt20", "ndt20_skin0.8", "ndt20_stiff0.05"]
    ok = table[table.status == "ok"]
    assert set(ok.setting) == {"ndt10", "ndt20", "ndt20_skin0.8"}
    assert (ok.wall_s_per_rev > 0).all() and (ok.particle_steps_per_s > 0).all()
    assert (table.n_seeds == 2).all()
    # the coarser step costs less per revolution and errs more at contact level
    r10, r20 = table.set_index("setting").loc["ndt10"], table.set_index("setting").loc["ndt20"]
    assert r10.e_rel_error > r20.e_rel_error and r10.contact_time_rel_error > r20.contact_time_rel_error
    # the table's means and differences are those of the per-seed runs (recomputed here)
    runs = {s: [json.loads((out_dir / "drum" / f"{s}_s{k}.json").read_text()) for k in (1, 2)]
            for s in ("ndt10", "ndt20")}
    for metric in ("surface_angle_deg", "radial_segregation", "delta_seg_mean"):
        means = {s: np.mean([r[metric] for r in rows]) for s, rows in runs.items()}
        assert r10[metric] == pytest.approx(means["ndt10"], rel=1e-9, abs=1e-12)
        assert r10[f"{metric}_diff"] == pytest.approx(means["ndt10"] - means["ndt20"], rel=1e-9, abs=1e-12)
    bad = table.set_index("setting").loc["ndt20_stiff0.05"]
    assert bad.status == "unstable" and bad.n_unstable == 2
    row = json.loads((out_dir / "drum" / "ndt20_stiff0.05_s1.json").read_text())
    assert row["status"] == "unstable" and "overlap" in row["error"]
    img = mpimg.imread(out_dir / "speed_vs_error.png")
    assert img.shape[0] > 300 and img[..., :3].std() > 0.01


def test_accuracy_settings_are_checked(tmp_path):
    good = tmp_path / "acc.yaml"
    good.write_text(yaml.safe_dump(TINY))
    acc = accuracy.load_config(good)
    assert acc["skins_rs"] == [0.8] and acc["shortcut_dt_fraction"] == 20
    for change, text in [({"dt_fractions": [3]}, "dt_fractions.0: 3 is less than the minimum of 5"),
                         ({"colour": 1}, "'colour' was unexpected"),
                         ({"reference": "ndt99"}, "reference: 'ndt99' is not one of the settings"),
                         ({"base": {"fill_fraction": 0.9}}, "base: fill_fraction = 0.9 is out of range")]:
        bad = tmp_path / "bad.yaml"
        bad.write_text(yaml.safe_dump({**TINY, **change}))
        with pytest.raises(accuracy.AccuracyConfigError, match="invalid accuracy settings") as err:
            accuracy.load_config(bad)
        assert text in str(err.value)


def test_skin_follows_the_base_radius():
    s = accuracy.Setting("ndt30_skin0.5", 30.0, skin_rs=0.5)
    assert s.overrides(r_small=2.0e-3)["skin"] == pytest.approx(1.0e-3)
    assert s.overrides()["skin"] == pytest.approx(1.2e-3)  # the engine's R_S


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
