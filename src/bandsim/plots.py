"""Figures of the paper from run files and phase tables (PNG, matplotlib Agg canvas).

Uses matplotlib's object API (``Figure`` + ``FigureCanvasAgg``): no pyplot state and no change
of the global backend. Imports ``bandsim.analysis`` only, never the engine.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from .analysis.bands import binary_map
from .analysis.merging import grain_labels, snapshot_bands, snapshot_index
from .analysis.segregation import slice_edges

__all__ = [
    "plot_spacetime",
    "plot_spacetime_binary",
    "plot_delta_seg",
    "plot_phase_oscillation",
    "plot_phase_bands",
    "plot_drum_side",
    "plot_large_by_band",
    "plot_band_tracks",
    "plot_radial_core",
]

SMALL_COLOUR = "#e8a33d"
LARGE_COLOUR = "#2b5fa8"
# Fig. 5a: yellow for the left band, blue for the middle one, grey for the right one; more bands
# continue with further distinct colours.
BAND_COLOURS = ["#e6c229", "#2f6fd0", "#9a9a9a", "#c0392b", "#27ae60", "#8e44ad", "#16a085", "#d35400"]

DPI = 120


def _figure(width=6.4, height=4.8) -> Figure:
    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", dpi=DPI, bbox_inches="tight")
    return path


def _time_edges(rotation) -> np.ndarray:
    """Cell edges (rev) around sample revolutions, for pcolormesh."""
    r = np.asarray(rotation, dtype=float)
    if r.size == 1:
        return np.array([r[0] - 0.5, r[0] + 0.5])
    mid = 0.5 * (r[1:] + r[:-1])
    return np.concatenate([[r[0] - (mid[0] - r[0])], mid, [r[-1] + (r[-1] - mid[-1])]])


def _spacetime_axes(ds):
    cs = ds["cs"].transpose("time", "z").values
    z_edges_cm = 100.0 * slice_edges(ds["z"].values, float(ds.attrs["drum_length"]))
    t_edges = _time_edges(ds["rotation"].values)
    return cs, z_edges_cm, t_edges


def plot_spacetime(ds, path, title: str | None = None) -> Path:
    """Grey-scale space-time plot of c_s(z, t) (paper Fig. 3): z across (cm), revolutions up.

    Darker = more small beads; colour bar in small beads per slice.
    """
    cs, z_edges, t_edges = _spacetime_axes(ds)
    fig = _figure(5.0, 6.0)
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(z_edges, t_edges, cs, cmap="gray_r", shading="flat", rasterized=True)
    ax.set_xlabel("axial position z (cm)")
    ax.set_ylabel("time (revolutions)")
    ax.set_title(title or "space-time plot of $c_s(z,t)$")
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label("small beads per slice")
    return _save(fig, path)


def plot_spacetime_binary(ds, path, title: str | None = None) -> Path:
    """Binary space-time map (paper Fig. 1a): black where the slice holds more than N_s / #slices small beads."""
    cs, z_edges, t_edges = _spacetime_axes(ds)
    binary = binary_map(cs).astype(int)
    fig = _figure(5.0, 6.0)
    ax = fig.add_subplot()
    cmap = ListedColormap(["white", "black"])
    mesh = ax.pcolormesh(
        z_edges, t_edges, binary, cmap=cmap, norm=BoundaryNorm([-0.5, 0.5, 1.5], 2), shading="flat", rasterized=True
    )
    ax.set_xlabel("axial position z (cm)")
    ax.set_ylabel("time (revolutions)")
    ax.set_title(title or "small-bead rich slices (count > $N_s$/#slices)")
    cbar = fig.colorbar(mesh, ax=ax, ticks=[0, 1])
    cbar.ax.set_yticklabels(["L: count ≤ mean", "S: count > mean"])
    cbar.set_label("slice class (small beads per slice vs $N_s$/#slices)")
    return _save(fig, path)


def plot_delta_seg(df_series, path, delta_seg_mixed: float | None = None, title: str | None = None) -> Path:
    """Delta_seg, Delta_left and Delta_right vs revolutions (paper Figs. 2 and 4).

    ``df_series`` is ``delta_seg_series(ds)``; the mixed-state noise floor is a dashed line.
    """
    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot()
    r = df_series["rotation"]
    ax.plot(r, df_series["delta_seg"], color="k", lw=1.5, label=r"$\Delta^{seg}$")
    ax.plot(r, df_series["delta_seg_left"], color="tab:blue", lw=0.9, label=r"$\Delta^{seg}_{left}$ [0, l/2]")
    ax.plot(r, df_series["delta_seg_right"], color="tab:red", lw=0.9, label=r"$\Delta^{seg}_{right}$ [l/2, l]")
    if delta_seg_mixed is not None and np.isfinite(delta_seg_mixed):
        ax.axhline(delta_seg_mixed, color="0.4", ls="--", lw=1.0, label=f"random mixture ({delta_seg_mixed:.3f})")
    ax.set_xlabel("time (revolutions)")
    ax.set_ylabel(r"segregation function $\Delta^{seg}$ (dimensionless)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or "degree of axial segregation")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _grid(table, value: str):
    """(matrix [contrast, length], lengths (m), contrasts) of ``value`` from a phase table."""
    pivot = table.pivot_table(index="contrast", columns="drum_length", values=value, aggfunc="first")
    pivot = pivot.sort_index(axis=0).sort_index(axis=1)
    return pivot.to_numpy(dtype=float), pivot.columns.to_numpy(dtype=float), pivot.index.to_numpy(dtype=float)


def _heatmap(ax, fig, table, value, cbar_label, vmin=None, vmax=None, cmap="viridis", annotate=None):
    grid, lengths, contrasts = _grid(table, value)
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax)
    ax.set_xticks(range(lengths.size), [f"{100 * v:g}" for v in lengths])
    ax.set_yticks(range(contrasts.size), [f"{v:.3g}" for v in contrasts])
    ax.set_xlabel("drum length l (cm)")
    ax.set_ylabel(r"friction contrast $\mu_{SS}/\mu_{LL}$ (dimensionless)")
    cbar = fig.colorbar(image, ax=ax)
    cbar.set_label(cbar_label)
    if annotate is not None:
        lookup = {(float(row.drum_length), float(row.contrast)): row for row in table.itertuples(index=False)}
        finite = grid[np.isfinite(grid)]
        mid = 0.5 * (finite.min() + finite.max()) if finite.size else 0.0
        for i, c in enumerate(contrasts):
            for j, length in enumerate(lengths):
                row = lookup.get((float(length), float(c)))
                if row is None:
                    ax.text(j, i, "no runs", ha="center", va="center", fontsize=7, color="0.5")
                    continue
                colour = "white" if not np.isfinite(grid[i, j]) or grid[i, j] < mid else "black"
                ax.text(j, i, annotate(row), ha="center", va="center", fontsize=7, color=colour)
    return image


def plot_phase_oscillation(table, path, title: str | None = None) -> Path:
    """Heat map of the fraction of seeds oscillating over (drum length, contrast); cells annotated
    with the fraction, the median period (rev) and the number of seeds."""

    def label(row):
        period = row.median_period_rotations
        p = f"T={period:.3g} rev" if np.isfinite(period) else "T: -"
        return f"{row.fraction_oscillating:.2f}\n{p}\nn={row.n_seeds}"

    fig = _figure(7.0, 5.0)
    ax = fig.add_subplot()
    _heatmap(ax, fig, table, "fraction_oscillating", "fraction of seeds oscillating (dimensionless)", 0, 1, "magma",
             label)
    ax.set_title(title or "oscillating bands: fraction of seeds")
    return _save(fig, path)


def plot_phase_bands(table, path, title: str | None = None, convention: str | None = None) -> Path:
    """Heat maps of the median numbers of S-bands and of L-bands over (drum length, contrast);
    cells annotated with median [min-max] and the number of seeds. The title says which counting
    convention the table holds: ``convention`` ("full" or "paper"), else the table's
    ``attrs["convention"]`` (set by ``phase_bands``), else "full"."""
    convention = convention or table.attrs.get("convention", "full")
    if convention not in ("full", "paper"):
        raise ValueError(f"convention = {convention!r}; allowed: 'full', 'paper'")
    what = ("paper's convention: S-bands at the end caps not counted" if convention == "paper"
            else "every band counted, those at the end caps included")
    fig = _figure(12.0, 5.0)
    for k, species in enumerate(("s", "l")):
        ax = fig.add_subplot(1, 2, k + 1)

        def label(row, sp=species):
            med, lo, hi = (getattr(row, f"n_{sp}_bands_{q}") for q in ("median", "min", "max"))
            return f"{med:g} [{lo:g}-{hi:g}]\nn={row.n_seeds}"

        _heatmap(ax, fig, table, f"n_{species}_bands_median", f"median number of {species.upper()}-bands (bands)",
                 cmap="viridis", annotate=label)
        ax.set_title(f"final {species.upper()}-bands (median over seeds)")
    fig.suptitle((title or "number of bands in the final state") + f"\n({what})")
    return _save(fig, path)


def _snapshot(ds, which):
    """Index of a snapshot given as None (the last), an index (int) or revolutions (float)."""
    revs = np.asarray(ds["snapshot_rotation"].values, dtype=float)
    if which is None:
        return int(np.argmax(revs))
    if isinstance(which, (int, np.integer)) and not isinstance(which, bool):
        if not 0 <= which < revs.size:
            raise ValueError(f"snapshot = {which!r}; allowed: 0 to {revs.size - 1}")
        return int(which)
    return snapshot_index(ds, float(which))


def _grains(ax, z, y, radius, colours, depth):
    """Grains as circles to scale (data units), the farthest drawn first so that nearer ones hide them."""
    order = np.argsort(-np.asarray(depth))
    coll = EllipseCollection(2 * radius[order], 2 * radius[order], np.zeros(order.size), units="xy",
                             offsets=np.column_stack([z[order], y[order]]), offset_transform=ax.transData,
                             facecolors=np.asarray(colours, dtype=object)[order], edgecolors="k", linewidths=0.15)
    ax.add_collection(coll)


def _drum_frame(ax, ds):
    length = 100 * float(ds.attrs["drum_length"])
    r_d = 100 * float(ds.attrs.get("drum_radius", 0.096))
    ax.add_patch(Rectangle((0, -r_d), length, 2 * r_d, fill=False, edgecolor="0.3", lw=0.8))
    ax.set_xlim(-0.02 * length, 1.02 * length)
    ax.set_ylim(-1.05 * r_d, 1.05 * r_d)
    ax.set_aspect("equal")
    ax.set_xlabel("axial position z (cm)")
    ax.set_ylabel("height y (cm)")


def plot_drum_side(ds, path, snapshot=None, title: str | None = None) -> Path:
    """The drum seen from the side (paper Fig. 1b): every grain of one snapshot as a circle of its
    own radius at (z, y) in cm, seen along x (nearer grains in front), small and large coloured.

    ``snapshot``: None (the last), an index, or revolutions (float: the snapshot nearest)."""
    i = _snapshot(ds, snapshot)
    pos = 100.0 * ds["snapshot_position"].isel(snapshot=i).transpose("grain", "xyz").values.astype(float)
    radius = 100.0 * ds["grain_radius"].values.astype(float)
    small = ds["grain_species"].values == 0
    length = float(ds.attrs["drum_length"])
    fig = _figure(min(16.0, 3.0 + 30.0 * length), 3.6)
    ax = fig.add_subplot()
    _grains(ax, pos[:, 2], pos[:, 1], radius, np.where(small, SMALL_COLOUR, LARGE_COLOUR), pos[:, 0])
    _drum_frame(ax, ds)
    rev = float(ds["snapshot_rotation"].values[i])
    ax.set_title(title or f"drum seen from the side at {rev:g} revolutions (grains to scale; "
                          f"small: orange, large: blue)")
    return _save(fig, path)


def plot_large_by_band(ds, path, t0: float, snapshots=None, title: str | None = None) -> Path:
    """Large grains coloured by the band they sat in at ``t0`` (rev), at several snapshots (paper
    Fig. 5a; small grains not shown). Grains in S-bands at t0 are black.

    ``snapshots``: revolutions or indices (default: every snapshot from t0 on)."""
    i0 = snapshot_index(ds, t0)
    bands, slice_of, _ = snapshot_bands(ds, i0)
    labels = grain_labels(bands, slice_of)
    revs = np.asarray(ds["snapshot_rotation"].values, dtype=float)
    idx = [i for i in np.argsort(revs) if revs[i] >= revs[i0]] if snapshots is None else [_snapshot(ds, w)
                                                                                          for w in snapshots]
    large = ds["grain_species"].values == 1
    l_bands = [k for k, (sp, _, _) in enumerate(bands) if sp == "L"]
    colour_of = {k: BAND_COLOURS[n % len(BAND_COLOURS)] for n, k in enumerate(l_bands)}
    colours = np.array([colour_of.get(int(k), "black") for k in labels[large]], dtype=object)
    radius = 100.0 * ds["grain_radius"].values.astype(float)[large]
    length = float(ds.attrs["drum_length"])
    fig = _figure(min(16.0, 3.0 + 30.0 * length), 2.6 * len(idx) + 0.8)
    fig.subplots_adjust(hspace=0.5)
    for row, i in enumerate(idx):
        ax = fig.add_subplot(len(idx), 1, row + 1)
        pos = 100.0 * ds["snapshot_position"].isel(snapshot=int(i)).transpose("grain", "xyz").values.astype(float)
        _grains(ax, pos[large, 2], pos[large, 1], radius, colours, pos[large, 0])
        _drum_frame(ax, ds)
        ax.set_title(f"{revs[i]:g} revolutions", fontsize=9)
    edges = 100.0 * slice_edges(ds["z"].values, length)
    legend = ", ".join(f"{edges[a]:.0f}-{edges[b]:.0f} cm" for k, (sp, a, b) in enumerate(bands) if sp == "L")
    fig.suptitle(title or f"large grains coloured by their L-band at {revs[i0]:g} rev ({legend}; "
                          f"black: in an S-band)")
    return _save(fig, path)


def plot_band_tracks(tracks, path, title: str | None = None) -> Path:
    """Band edges over time (from ``band_tracks``): each band's left and right edges (cm) against
    revolutions, S-bands shaded, so that moving and breathing bands can be told apart."""
    fig = _figure(7.0, 5.0)
    ax = fig.add_subplot()
    for k, g in tracks.groupby("band", sort=True):
        colour = SMALL_COLOUR if g["species"].iloc[0] == "S" else LARGE_COLOUR
        r = g["rotation"].to_numpy(float)
        left, right = 100 * g["left_m"].to_numpy(float), 100 * g["right_m"].to_numpy(float)
        ax.fill_betweenx(r, left, right, color=colour, alpha=0.35 if g["species"].iloc[0] == "S" else 0.12, lw=0)
        ax.plot(100 * g["centre_m"].to_numpy(float), r, color=colour, lw=0.6, ls="--")
    ax.set_xlabel("axial position z (cm)")
    ax.set_ylabel("time (revolutions)")
    ax.set_title(title or "band edges (shaded: orange S-bands, blue L-bands; dashed: centres)")
    return _save(fig, path)


def plot_radial_core(core, path, title: str | None = None) -> Path:
    """The radial core index 1 - <r>_S/<r>_L inside the L-bands and over the whole drum against
    revolutions (``radial_core_series``)."""
    fig = _figure(7.0, 4.0)
    ax = fig.add_subplot()
    ax.plot(core["rotation"], core["core_l_bands"], color=LARGE_COLOUR, lw=1.0, label="in the L-band slices")
    ax.plot(core["rotation"], core["core_all"], color="0.4", lw=0.8, label="whole drum (every slice)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time (revolutions)")
    ax.set_ylabel(r"radial core $1 - \langle r\rangle_S / \langle r\rangle_L$ (dimensionless)")
    ax.set_title(title or "radial core of small beads")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)
