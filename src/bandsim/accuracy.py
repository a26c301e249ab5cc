"""Speed against error: what each time step and shortcut costs, measured (docs/accuracy.md).

Settings are named variations of a base run: the time step (dt = t_c/N_dt), the neighbour-list
skin (speed only) and the stiffness shortcut (k0 -> s k0, gamma0 -> sqrt(s) gamma0, e held).
Errors at two levels:
  contact: restitution, contact time, oblique-impact tangential velocity and spin (collide),
           against the analytical values of the paper's law;
  drum:    dynamic angle of repose, radial segregation index and Delta_seg over the first
           revolutions, as means over seeds with 95 % confidence intervals, against the
           reference setting (N_dt = 60).
A setting that goes unstable is recorded with its error message, never dropped.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .params import RunConfig


@dataclass(frozen=True)
class Setting:
    name: str
    dt_fraction: float
    skin_rs: float | None = None  # skin in units of R_S (None: engine default 0.4)
    stiffness_scale: float = 1.0

    def overrides(self, r_small: float | None = None) -> dict:
        """RunConfig keys of this setting; the skin (m) is skin_rs x ``r_small`` (default: the
        engine's R_S)."""
        d = {"dt_fraction": self.dt_fraction, "stiffness_scale": self.stiffness_scale}
        if self.skin_rs is not None:
            d["skin"] = self.skin_rs * (RunConfig().r_small if r_small is None else r_small)
        return d


# Names settings_from_config gives: ndt<N>, ndt<N>_skin<S>, ndt<N>_stiff<s> (the workflow's wildcard).
SETTING_PATTERN = r"ndt[0-9]+(_skin[0-9.e+-]+|_stiff[0-9.e+-]+)?"


class AccuracyConfigError(ValueError):
    """A bad accuracy settings file; the message names the key."""


def load_config(path) -> dict:
    """Read and check an accuracy settings file (bandsim/schemas/accuracy.schema.yaml, then the
    base drum as a RunConfig and the reference as one of the settings); defaults filled in."""
    from importlib.resources import files

    import yaml
    from jsonschema import Draft202012Validator

    from .params import ConfigError, read_yaml

    acc = read_yaml(path, "accuracy settings file", AccuracyConfigError)
    schema = yaml.safe_load((files("bandsim") / "schemas" / "accuracy.schema.yaml").read_text())
    errors = list(Draft202012Validator(schema).iter_errors(acc))
    if errors:
        where = [".".join(str(p) for p in e.absolute_path) or "(top level)" for e in errors]
        raise AccuracyConfigError(f"invalid accuracy settings {path}: "
                                  + "; ".join(f"{w}: {e.message}" for w, e in zip(where, errors)))
    for key, spec in schema["properties"].items():
        if "default" in spec:
            acc.setdefault(key, spec["default"])
    try:
        RunConfig.from_dict(acc["base"])
    except ConfigError as exc:
        raise AccuracyConfigError(f"invalid accuracy settings {path}: base: {exc}") from None
    names = [s.name for s in settings_from_config(acc)]
    if acc["reference"] not in names:
        raise AccuracyConfigError(f"invalid accuracy settings {path}: reference: {acc['reference']!r} is not "
                                  f"one of the settings ({', '.join(names)})")
    return acc


def settings_from_config(acc: dict) -> list[Setting]:
    """The settings an accuracy config asks for (keys: dt_fractions, skins_rs, stiffness_scales,
    shortcut_dt_fraction)."""
    out = [Setting(f"ndt{int(n)}", float(n)) for n in acc["dt_fractions"]]
    base = float(acc.get("shortcut_dt_fraction", 30))
    out += [Setting(f"ndt{int(base)}_skin{s:g}", base, skin_rs=float(s)) for s in acc.get("skins_rs", [])]
    out += [Setting(f"ndt{int(base)}_stiff{s:g}", base, stiffness_scale=float(s))
            for s in acc.get("stiffness_scales", [])]
    return out


def setting_by_name(acc: dict, name: str) -> Setting:
    for s in settings_from_config(acc):
        if s.name == name:
            return s
    raise KeyError(f"no accuracy setting named {name!r}")


# ---- contact level ------------------------------------------------------------------------
OBLIQUE = [("SW", 0.1, 45.0, 0.0), ("LW", 0.1, 60.0, 0.0), ("SW", 0.5, 30.0, 0.0)]


def contact_errors(setting: Setting, paper: RunConfig | None = None) -> dict:
    """Largest relative errors over the pair types, against the paper's law (not the shortcut's:
    a softened spring's longer contact is part of its cost)."""
    from .collide import collide

    paper = paper or RunConfig()
    cfg = paper.replace(**{k: v for k, v in setting.overrides().items() if k != "skin"})
    e_err, t_err, tan_err = [], [], []
    for pair in ("SS", "SL", "LL", "SW", "LW"):
        r = collide(pair, speed=0.5, config=cfg)
        ref = paper.pair_table()[pair]
        e_err.append(abs(r["e_measured"] / ref["e_clipped"] - 1))
        t_err.append(abs(r["contact_time"] / ref["t_c_clipped"] - 1))
    for pair, mu, angle, spin in OBLIQUE:
        c = cfg.replace(mu_sw=mu, mu_lw=mu)
        r = collide(pair, speed=0.5, angle_deg=angle, spin=spin, config=c)
        radius = cfg.r_small if pair == "SW" else cfg.resolved.r_large
        tan_err.append(abs(r["tangential_velocity"] - r["tangential_velocity_expected"]) / 0.5)
        tan_err.append(abs(radius * (r["spin_after"] - r["spin_expected"])) / 0.5)
    return dict(setting=setting.name, dt_fraction=setting.dt_fraction,
                stiffness_scale=setting.stiffness_scale, skin_rs=setting.skin_rs,
                e_rel_error=max(e_err), contact_time_rel_error=max(t_err),
                tangential_error=max(tan_err))


# ---- drum level ---------------------------------------------------------------------------
def drum_run(setting: Setting, seed: int, base: dict) -> dict:
    """One short drum run of the base config with the setting; metrics and cost."""
    from .analysis.segregation import delta_seg
    from .runner import simulate
    from .system import SimulationError

    r_small = RunConfig.from_dict(base).r_small
    cfg = RunConfig.from_dict({**base, **setting.overrides(r_small), "seed": seed})
    row = dict(setting=setting.name, seed=seed, dt_fraction=setting.dt_fraction,
               stiffness_scale=setting.stiffness_scale, skin_rs=setting.skin_rs,
               n_grains=cfg.n_small + cfg.n_large, revolutions=cfg.revolutions, dt=cfg.dt)
    t0 = time.perf_counter()
    try:
        ds = simulate(cfg, progress=False)
    except SimulationError as exc:
        row.update(status="unstable", error=str(exc), wall_s=time.perf_counter() - t0)
        return row
    rot = ds.rotation.values
    late = rot >= 0.5 * rot[-1]
    dseg = delta_seg(ds.cs.values, ds.z.values, float(ds.attrs["drum_length"]))
    row.update(
        status="ok",
        wall_s_per_rev=float(ds.attrs["rotation_wall_time_s"]) / float(rot[-1]),
        particle_steps_per_s=float(ds.attrs["particle_steps_per_s"]),
        surface_angle_deg=float(np.nanmean(ds.surface_angle.values[late])),
        radial_segregation=float(ds.radial_segregation.values[-1]),
        delta_seg_mean=float(np.mean(dseg[1:])),
        worst_overlap=float(ds.attrs["worst_overlap"]),
    )
    return row


METRICS = ("surface_angle_deg", "radial_segregation", "delta_seg_mean")


def mean_ci(values, level: float = 0.95) -> tuple[int, float, float]:
    """(n, mean, half-width of the Student-t confidence interval) of the finite ``values``: the
    interval of a mean over seeds. The half-width is NaN for fewer than 2 values, the mean too
    for none."""
    from scipy import stats

    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size == 0:
        return 0, math.nan, math.nan
    if v.size == 1:
        return 1, float(v[0]), math.nan
    return v.size, float(v.mean()), float(stats.t.ppf(0.5 + level / 2, v.size - 1) * v.std(ddof=1)
                                          / math.sqrt(v.size))


def summarize(drum: pd.DataFrame, contact: pd.DataFrame, reference: str) -> pd.DataFrame:
    """One row per setting: cost, contact errors, drum means +- CI and differences from the
    reference setting (difference of means, CI of the difference)."""
    rows = []
    ok = drum[drum.status == "ok"]
    ref = ok[ok.setting == reference]
    for name, g in drum.groupby("setting", sort=False):
        good = g[g.status == "ok"]
        row = dict(setting=name, dt_fraction=g.dt_fraction.iloc[0],
                   stiffness_scale=g.stiffness_scale.iloc[0], skin_rs=g.skin_rs.iloc[0],
                   n_seeds=len(g), n_unstable=int((g.status != "ok").sum()),
                   status="ok" if len(good) == len(g) else "unstable",
                   wall_s_per_rev=good.wall_s_per_rev.mean() if len(good) else math.nan,
                   particle_steps_per_s=good.particle_steps_per_s.mean() if len(good) else math.nan)
        for m in METRICS:
            _, mean, ci = mean_ci(good[m])
            _, rmean, rci = mean_ci(ref[m])
            row[f"{m}"] = mean
            row[f"{m}_ci95"] = ci
            row[f"{m}_diff"] = mean - rmean
            row[f"{m}_diff_ci95"] = math.hypot(ci, rci) if np.isfinite(ci) and np.isfinite(rci) else math.nan
        rows.append(row)
    out = pd.DataFrame(rows).merge(contact, on=["setting"], how="left", suffixes=("", "_c"))
    ref_cost = out.loc[out.setting == "ndt30", "wall_s_per_rev"]
    if len(ref_cost):
        out["speedup_vs_ndt30"] = float(ref_cost.iloc[0]) / out.wall_s_per_rev
    return out[[c for c in out.columns if not c.endswith("_c")]]


def plot(summary: pd.DataFrame, path) -> None:
    """Cost (wall s per revolution) against error, one point per setting, unstable ones marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 8))
    FigureCanvasAgg(fig)
    panels = [
        ("e_rel_error", "max relative error of e (contact level)", False),
        ("tangential_error", "max oblique-impact error / impact speed", False),
        ("surface_angle_deg_diff", "angle of repose - reference (deg)", True),
        ("radial_segregation_diff", "radial segregation index - reference", True),
    ]
    for k, (col, label, with_ci) in enumerate(panels):
        ax = fig.add_subplot(2, 2, k + 1)
        ok = summary[summary.status == "ok"]
        bad = summary[summary.status != "ok"]
        y = ok[col].abs() if not with_ci else ok[col]
        if with_ci:
            ax.errorbar(ok.wall_s_per_rev, y, yerr=ok[f"{col}_ci95"], fmt="o", capsize=3)
            ax.axhline(0.0, color="grey", lw=0.8)
        else:
            ax.plot(ok.wall_s_per_rev, y, "o")
            ax.set_yscale("log")
        for _, r in ok.iterrows():
            ax.annotate(r.setting, (r.wall_s_per_rev, r[col] if with_ci else abs(r[col])),
                        fontsize=7, xytext=(3, 3), textcoords="offset points")
        for _, r in bad.iterrows():
            ax.annotate(f"{r.setting}: unstable", (0.02, 0.95 - 0.06 * list(bad.setting).index(r.setting)),
                        xycoords="axes fraction", color="red", fontsize=8)
        ax.set_xscale("log")
        ax.set_xlabel("cost: wall seconds per drum revolution (1 core)")
        ax.set_ylabel(label)
    n = int(summary.n_seeds.max()) if len(summary) else 0
    fig.suptitle(f"bandsim speed against error ({n} seeds per setting, bars: 95 % CI)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def write_json(obj, path) -> None:
    with open(path, "w") as fh:
        json.dump(obj, fh, indent=2, default=float)
