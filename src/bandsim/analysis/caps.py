"""The thin layer on each end cap, from the surface-gap histograms of schema version 2.

The run file counts the small and large beads near each cap by their surface gap g (g = z - R
at the left cap, l - z - R at the right one; bins of R_S / 4; ``cap_cs``, ``cap_cl`` with dims
(time, cap, gap)). Counting by the surface rather than the centre removes the excluded-volume
bias of a flat wall: in a mixed bed the beads of both species whose surfaces lie within a gap
delta of the cap number n_i A delta (n_i the number density, A the cap area), so the contact
layer has the bed's number mixture. Counting by centres instead, a small bead's centre can come
within R_S of the cap and a large one's only within R_L, which by itself enriches the end slices
in small beads.

Decision rule (per cap, over the samples of the final state):

* contact layer: the beads with g < ``contact_gap`` (default R_S / 2, the first two bins: beads
  touching the cap or nearly so; a second layer starts at g >= 2 R_S);
* reference: the bed's number fraction of small beads p = N_S / (N_S + N_L) (the contact
  layer of a mixed bed has it, see above);
* statistic: the final-state samples are cut into B = 10 consecutive batches (fewer if there
  are fewer samples, at least 2); f_b is the number fraction of small beads among the contact
  beads of batch b; t = (mean f_b - p) / SE with SE the larger of the batch-means standard
  error sd(f_b) / sqrt(B) (which allows for the samples' correlation in time) and the binomial
  error of B independent snapshots sqrt(p (1 - p) / (B n_c)) (n_c contact beads per sample: a
  bed that does not rearrange is no more informative than that);
* species: "S" when t >= t_c, "L" when t <= -t_c, "mixed" otherwise, with t_c the two-sided
  Student quantile (B - 1 degrees of freedom) at ``level`` / 2 per cap (Bonferroni over the
  two caps: a mixed bed is called layered on either cap with probability <= level, 0.01);
* reported share: the volume share of S in the contact layer, n_S,c R_S^3 / (n_S,c R_S^3 +
  n_L,c R_L^3), beside the bed's own volume share (0.5 for the paper's mixture).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import t as student_t

__all__ = ["has_cap_histograms", "cap_layers", "cap_share_series"]

CAP_NAMES = ("left", "right")
N_BATCHES = 10


def has_cap_histograms(ds) -> bool:
    """True when the run file holds cap_cs and cap_cl with dims (time, cap, gap) (schema v2)."""
    return all(name in ds.data_vars and set(ds[name].dims) == {"time", "cap", "gap"} for name in ("cap_cs", "cap_cl"))


def _radii(ds):
    params = ds.attrs
    r_s = float(params.get("r_small", 2.4e-3))
    r_l = params.get("r_large")
    r_l = 2.0 * r_s if r_l is None or (isinstance(r_l, str) and r_l.lower() == "none") else float(r_l)
    return r_s, r_l


def _contact_counts(ds, contact_gap):
    """(n_s, n_l) arrays (time, cap) of beads with gap-bin centre < contact_gap (m)."""
    gap = np.asarray(ds["gap"].values, dtype=float)
    sel = gap < contact_gap
    if not sel.any():
        sel = gap <= gap.min()
    cs = ds["cap_cs"].transpose("time", "cap", "gap").values[..., sel].sum(axis=-1).astype(float)
    cl = ds["cap_cl"].transpose("time", "cap", "gap").values[..., sel].sum(axis=-1).astype(float)
    return cs, cl


def _volume_share(n_s, n_l, r_s, r_l):
    v_s, v_l = n_s * r_s**3, n_l * r_l**3
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(v_s + v_l > 0, v_s / (v_s + v_l), np.nan)


def cap_layers(ds, mask=None, contact_gap: float | None = None, level: float = 0.01) -> dict:
    """Species of the layer on each end cap (module docstring), over the samples ``mask``.

    Returns {"cap_layer_left", "cap_layer_right": "S" | "L" | "mixed" | None (no histograms or
    no contact beads), "cap_s_share_left", "cap_s_share_right": volume share of S in the contact
    layer (0..1), "cap_s_share_bed": the bed's volume share, "cap_t_left", "cap_t_right": the
    statistic t, "cap_contact_gap_m", "cap_level"}.
    """
    out = {f"cap_layer_{c}": None for c in CAP_NAMES}
    out.update({f"cap_s_share_{c}": None for c in CAP_NAMES})
    out.update({f"cap_t_{c}": None for c in CAP_NAMES})
    out.update(cap_s_share_bed=None, cap_contact_gap_m=None, cap_level=float(level))
    if not has_cap_histograms(ds):
        return out
    if not 0 < level < 1:
        raise ValueError(f"level = {level!r}; allowed: 0 < level < 1")
    r_s, r_l = _radii(ds)
    contact_gap = 0.5 * r_s if contact_gap is None else float(contact_gap)
    n_s_bed, n_l_bed = float(ds.attrs["n_small"]), float(ds.attrs["n_large"])
    p = n_s_bed / (n_s_bed + n_l_bed)
    cs, cl = _contact_counts(ds, contact_gap)
    if mask is not None:
        cs, cl = cs[np.asarray(mask, dtype=bool)], cl[np.asarray(mask, dtype=bool)]
    n_t = cs.shape[0]
    n_batches = min(N_BATCHES, n_t)
    out.update(cap_s_share_bed=float(_volume_share(n_s_bed, n_l_bed, r_s, r_l)), cap_contact_gap_m=contact_gap)
    if n_batches < 2:
        return out
    t_c = float(student_t.isf(level / 4.0, n_batches - 1))  # two-sided, two caps
    batches = np.array_split(np.arange(n_t), n_batches)
    for k, name in enumerate(CAP_NAMES[: cs.shape[1]]):
        n_s, n_l = cs[:, k], cl[:, k]
        n_c = float(np.mean(n_s + n_l))
        if not n_c > 0:
            continue
        bs = np.array([n_s[b].sum() for b in batches])
        bc = np.array([(n_s[b] + n_l[b]).sum() for b in batches])
        f = np.where(bc > 0, bs / np.maximum(bc, 1), np.nan)
        f = f[np.isfinite(f)]
        if f.size < 2:
            continue
        se = max(float(np.std(f, ddof=1)) / np.sqrt(f.size), np.sqrt(p * (1.0 - p) / (f.size * n_c)))
        t = (float(np.mean(f)) - p) / se if se > 0 else 0.0
        out[f"cap_layer_{name}"] = "S" if t >= t_c else "L" if t <= -t_c else "mixed"
        out[f"cap_s_share_{name}"] = float(_volume_share(n_s.mean(), n_l.mean(), r_s, r_l))
        out[f"cap_t_{name}"] = float(t)
    return out


def cap_share_series(ds, contact_gap: float | None = None) -> pd.DataFrame:
    """Per sample: rotation (rev) and the volume share of S in the contact layer of each cap
    (cap_s_share_left, cap_s_share_right, 0..1, NaN without contact beads); empty without the
    histograms."""
    if not has_cap_histograms(ds):
        return pd.DataFrame(columns=["rotation", "cap_s_share_left", "cap_s_share_right"])
    r_s, r_l = _radii(ds)
    cs, cl = _contact_counts(ds, 0.5 * r_s if contact_gap is None else float(contact_gap))
    share = _volume_share(cs, cl, r_s, r_l)
    df = pd.DataFrame({"rotation": np.asarray(ds["rotation"].values, dtype=float)})
    for k, name in enumerate(CAP_NAMES[: share.shape[1]]):
        df[f"cap_s_share_{name}"] = share[:, k]
    return df
