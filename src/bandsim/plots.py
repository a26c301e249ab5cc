"""Figures of the paper from run files and phase tables (PNG, matplotlib Agg canvas).

Uses matplotlib's object API (``Figure`` + ``FigureCanvasAgg``): no pyplot state and no change
of the global backend. Imports ``bandsim.analysis`` only, never the engine.
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.colors import BoundaryNorm, LinearSegmentedColormap, ListedColormap, Normalize, TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from .analysis.bands import binary_map
from .analysis.merging import grain_labels, snapshot_bands, snapshot_index
from .analysis.segregation import slice_edges

__all__ = [
    "plot_spacetime",
    "plot_spacetime_binary",
    "plot_delta_seg",
    "plot_phase_oscillation",
    "plot_phase_bands",
    "plot_phase_cap_layer",
    "phase_axis_label",
    "PHASE_AXIS_LABELS",
    "plot_drum_side",
    "plot_drum_3d",
    "plot_large_by_band",
    "plot_band_tracks",
    "plot_radial_core",
    "plot_ratio_spectrum",
    "plot_descriptors",
    "plot_core_map",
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


def plot_spacetime_panels(panels, path, title: str | None = None) -> Path:
    """Space-time plots of c_s(z, t) side by side (the paper's Fig. 3 shows runs B and C so):
    ``panels`` is a list of (title, Dataset); one grey scale (small beads per slice) for all."""
    axes_of = [_spacetime_axes(ds) for _, ds in panels]
    vmax = max(float(np.nanmax(cs)) for cs, _, _ in axes_of)
    fig = _figure(3.6 * len(panels) + 1.2, 6.0)
    axes = fig.subplots(1, len(panels), sharey=True, squeeze=False)[0]
    for ax, (name, _), (cs, z_edges, t_edges) in zip(axes, panels, axes_of):
        mesh = ax.pcolormesh(z_edges, t_edges, cs, cmap="gray_r", shading="flat", rasterized=True, vmin=0, vmax=vmax)
        ax.set_xlabel("axial position z (cm)")
        ax.set_title(name)
    axes[0].set_ylabel("time (revolutions)")
    if title:
        fig.suptitle(title)
    cbar = fig.colorbar(mesh, ax=list(axes))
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


# Phase-diagram axes: column -> (label, unit shown, factor from the column's unit to the shown one).
# The columns are those of runs.csv (SI units; fractions as 0..1); an axis not listed is labelled
# with its column name and its values as they are.
PHASE_AXIS_LABELS = {
    "drum_length": ("drum length l", "cm", 100.0),
    "drum_length_cm": ("drum length l", "cm", 1.0),
    "contrast": (r"friction contrast $\mu_{SS}/\mu_{LL}$", "dimensionless", 1.0),
    "mu_cap": (r"end-cap friction $\mu_{cap} = \mu_{cap,S} = \mu_{cap,L}$", "dimensionless", 1.0),
    "mu_cap_s": (r"small bead - end cap friction $\mu_{cap,S}$", "dimensionless", 1.0),
    "mu_cap_l": (r"large bead - end cap friction $\mu_{cap,L}$", "dimensionless", 1.0),
    "mu_ss": (r"small-small friction $\mu_{SS}$", "dimensionless", 1.0),
    "mu_ll": (r"large-large friction $\mu_{LL}$", "dimensionless", 1.0),
    "mu_sl": (r"small-large friction $\mu_{SL}$", "dimensionless", 1.0),
    "mu_sw": (r"small bead - cylinder friction $\mu_{SW}$", "dimensionless", 1.0),
    "mu_lw": (r"large bead - cylinder friction $\mu_{LW}$", "dimensionless", 1.0),
    "fill_fraction": ("fill fraction (settled bed / drum volume)", "%", 100.0),
    "small_volume_fraction": ("small beads' share of the solid volume", "%", 100.0),
    "packing_fraction": ("packing fraction of the settled bed", "%", 100.0),
    "drum_radius": ("drum radius $R_d$", "cm", 100.0),
    "r_small": ("small-bead radius $R_S$", "mm", 1000.0),
    "r_large": ("large-bead radius $R_L$", "mm", 1000.0),
    "rotation_rate": ("rotation rate f", "rev/s", 1.0),
    "revolutions": ("revolutions simulated", "rev", 1.0),
    "dt_fraction": (r"time-step fraction $N_{dt}$ = $t_c$/dt", "dimensionless", 1.0),
    "stiffness_scale": ("stiffness scale s", "dimensionless", 1.0),
    "caps_rotate": ("end caps turn with the cylinder", "true/false", None),
    "seed": ("random seed of the filling", "-", None),
    "friction_solver": ("tangential friction law", "implicit / explicit", None),
}


def phase_axis_label(axis: str) -> str:
    """Axis label of a phase-diagram axis: its name and unit (PHASE_AXIS_LABELS), else the column name."""
    if axis not in PHASE_AXIS_LABELS:
        return axis
    name, unit, _ = PHASE_AXIS_LABELS[axis]
    return f"{name} ({unit})"


def _tick_labels(axis: str, values) -> list[str]:
    """Tick labels of an axis' values in its shown unit (PHASE_AXIS_LABELS); others as they are."""
    factor = PHASE_AXIS_LABELS.get(axis, (None, None, None))[2]
    out = []
    for v in values:
        if factor is not None and isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
            out.append(f"{factor * float(v):.4g}")
        else:
            out.append(f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v))
    return out


def _phase_axes(table, axes) -> tuple[str, str]:
    """The (x, y) columns of a phase table; an error naming any that the table lacks."""
    axes = (axes,) if isinstance(axes, str) else tuple(axes)
    if len(axes) != 2 or axes[0] == axes[1]:
        raise ValueError(f"axes = {axes!r}; allowed: two different columns of the phase table (x, y)")
    missing = [a for a in axes if a not in table.columns]
    if missing:
        raise ValueError(f"axes = {axes!r}: the phase table lacks {missing} (has {list(table.columns)})")
    return axes


def _grid(table, value: str, axes=("drum_length", "contrast")):
    """(matrix [y, x], x values, y values) of ``value`` from a phase table; axes = (x, y) columns."""
    x, y = axes
    pivot = table.pivot_table(index=y, columns=x, values=value, aggfunc="first", dropna=False)
    pivot = pivot.sort_index(axis=0).sort_index(axis=1)
    return pivot.to_numpy(dtype=float), pivot.columns.to_numpy(), pivot.index.to_numpy()


def _text_colour(image, value) -> str:
    """Black or white, whichever reads on the cell's colour (black on an empty, NaN cell)."""
    if not np.isfinite(value):
        return "black"
    r, g, b, _ = image.cmap(image.norm(value))
    return "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"


def _heatmap(ax, fig, table, value, cbar_label, vmin=None, vmax=None, cmap="viridis", annotate=None,
             axes=("drum_length", "contrast"), fontsize=7, norm=None):
    """Heat map of ``value`` over the (x, y) ``axes``, each axis labelled with its name and unit;
    ``annotate(row)`` (row: a cell's record, attributes by column name) gives each cell's text."""
    x, y = axes
    grid, xs, ys = _grid(table, value, axes)
    limits = {"norm": norm} if norm is not None else {"vmin": vmin, "vmax": vmax}
    image = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap, **limits)
    ax.set_xticks(range(xs.size), _tick_labels(x, xs))
    ax.set_yticks(range(ys.size), _tick_labels(y, ys))
    ax.set_xlabel(phase_axis_label(x))
    ax.set_ylabel(phase_axis_label(y))
    cbar = fig.colorbar(image, ax=ax)
    cbar.set_label(cbar_label)
    if annotate is not None:
        # records keep each column's dtype (n_seeds stays an int); SimpleNamespace takes any column name
        lookup = {(r[x], r[y]): SimpleNamespace(**r) for r in table.to_dict("records")}
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                row = lookup.get((xv, yv))
                if row is None:
                    ax.text(j, i, "no runs", ha="center", va="center", fontsize=fontsize, color="0.5")
                    continue
                ax.text(j, i, annotate(row), ha="center", va="center", fontsize=fontsize,
                        color=_text_colour(image, grid[i, j]))
    return image, cbar


def _over(axes) -> str:
    return "" if tuple(axes) == ("drum_length", "contrast") else f" over {axes[0]} x {axes[1]}"


# A measure over its threshold: blue below 1, white at 1 (the threshold), red above.
OVER_THRESHOLD_CMAP = LinearSegmentedColormap.from_list("over_threshold", [LARGE_COLOUR, "white", "#c0392b"])


def _called(row) -> bool:
    called = row.get("called")
    if called is None or (isinstance(called, float) and not np.isfinite(called)):
        called = row.get("above_threshold")
    return bool(called) if called is not None and not (isinstance(called, float) and np.isnan(called)) else False


def plot_phase_oscillation(table, path, title: str | None = None, axes=("drum_length", "contrast")) -> Path:
    """Heat map of an oscillation measure over its threshold (``over_threshold``: 1 = the
    threshold; bandsim.analysis.phase_oscillation) over the two ``axes`` (x, y; default drum
    length x contrast, each labelled with its name and unit). White at 1, blue below, red above,
    so a near miss shows. Called cells (``called``, else ``above_threshold``) are outlined and
    marked "called", and a thick dashed line runs between called and uncalled cells (the
    boundary of the oscillating region). Each cell is annotated with its value (its interval,
    where the measure has one), for the comparative measures the ratio with its interval, its
    component and p_adjusted, each seed's value (where the measure is per run), the median
    period of the runs the detector calls oscillating and the number of seeds."""
    axes = _phase_axes(table, axes)

    def num(v):
        return v is not None and isinstance(v, (int, float, np.floating)) and np.isfinite(v)

    def label(row):
        value = row.over_threshold
        text = f"{value:.2f}" if np.isfinite(value) else ("control" if getattr(row, "is_control", False) else "no control")
        by_seed = getattr(row, "over_threshold_by_seed", "")
        per_run = isinstance(by_seed, str) and bool(by_seed)
        if per_run and np.isfinite(value):
            text = f"median {text}"
        low, high = getattr(row, "over_threshold_low", None), getattr(row, "over_threshold_high", None)
        if num(low) and num(high):
            text += f" [{low:.2f}, {high:.2f}]"
        ratio, p_adj = getattr(row, "ratio", None), getattr(row, "p_adjusted", None)
        if num(ratio) and num(p_adj):
            component = getattr(row, "component", None)
            text += f"\nratio {ratio:.2g} [{row.ci_low:.2g}, {row.ci_high:.2g}]"
            text += f" ({component})" if isinstance(component, str) else ""
            text += f"\np_adj = {p_adj:.2g}"
        if per_run:
            text += "\n" + by_seed.replace(":", " ").replace(", ", " | ")
        period = row.median_period_rotations
        if np.isfinite(period):
            text += f"\nT = {period:.3g} rev"
        return text + f"\nn = {row.n_seeds}" + ("\ncalled" if _called(vars(row)) else "")

    values = np.asarray(table["over_threshold"], dtype=float)
    top = max(2.0, float(np.nanmax(values)) * 1.05) if np.isfinite(values).any() else 2.0
    norm = TwoSlopeNorm(vmin=0.0, vcenter=1.0, vmax=top)
    fig = _figure(8.0, 5.5)
    ax = fig.add_subplot()
    _, cbar = _heatmap(ax, fig, table, "over_threshold",
                       "measure / its threshold (dimensionless; line: 1, the threshold)",
                       cmap=OVER_THRESHOLD_CMAP, annotate=label, axes=axes, fontsize=7.0, norm=norm)
    cbar.ax.axhline(1.0, color="k", lw=1.5)
    _, xs, ys = _grid(table, "over_threshold", axes)
    called = {(r[axes[0]], r[axes[1]]) for r in table.to_dict("records") if _called(r)}
    inside = np.array([[(xv, yv) in called for xv in xs] for yv in ys], dtype=bool)
    for i, j in zip(*np.nonzero(inside)):
        ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="k", lw=3))
    # the boundary: every edge between a called cell and an uncalled one (not the grid's rim)
    padded = np.pad(inside, 1, constant_values=True)
    for i in range(ys.size):
        for j in range(xs.size):
            if not inside[i, j]:
                continue
            for di, dj, seg in ((0, 1, ((j + 0.5, j + 0.5), (i - 0.5, i + 0.5))), (0, -1, ((j - 0.5, j - 0.5), (i - 0.5, i + 0.5))),
                                (1, 0, ((j - 0.5, j + 0.5), (i + 0.5, i + 0.5))), (-1, 0, ((j - 0.5, j + 0.5), (i - 0.5, i - 0.5)))):
                if not padded[i + 1 + di, j + 1 + dj]:
                    ax.plot(*seg, color="#f1c40f", lw=4, ls="--", solid_capstyle="butt", zorder=5)
    ax.set_xlim(-0.5, xs.size - 0.5)
    ax.set_ylim(-0.5, ys.size - 0.5)
    ax.set_title(title or f"oscillation over its threshold{_over(axes)} (outlined: called; dashed: the boundary of "
                 "the called cells)", fontsize=9)
    return _save(fig, path)


def _seed_counts(text) -> list[tuple[str, float]]:
    """[(seed label, count)] from a ``s1:3, s2:2`` cell of bandsim.analysis.phase_bands ('-': NaN)."""
    out = []
    for part in str(text).split(","):
        if ":" in part:
            seed, value = part.strip().split(":", 1)
            out.append((seed, float(value) if value.strip() not in ("-", "") else np.nan))
    return out


def plot_phase_bands(table, path, title: str | None = None, axes=("drum_length", "contrast")) -> Path:
    """Band counts as integers over the two ``axes`` (x, y; default drum length x contrast): one
    panel for the L-bands and one for the S-bands; each cell is split into one column per seed,
    coloured by that seed's count on a scale of whole bands and labelled with it (from
    ``n_l_bands_by_seed`` / ``n_s_bands_by_seed`` of bandsim.analysis.phase_bands). The title
    says which counting convention the table holds (``table.attrs["convention"]``)."""
    axes = _phase_axes(table, axes)
    x, y = axes
    convention = table.attrs.get("convention", "paper")
    what = ("paper's convention: S-bands at the end caps not counted" if convention == "paper"
            else "every band counted, those at the end caps included")
    xs = np.array(sorted(table[x].unique(), key=_sort_key))
    ys = np.array(sorted(table[y].unique(), key=_sort_key))
    fig = _figure(12.0, 5.5)
    fig.subplots_adjust(top=0.80, wspace=0.3)
    for k, species in enumerate(("l", "s")):
        ax = fig.add_subplot(1, 2, k + 1)
        cells = {(r[x], r[y]): _seed_counts(r[f"n_{species}_bands_by_seed"]) for r in table.to_dict("records")}
        width = max([len(c) for c in cells.values()] + [1])
        image = np.full((ys.size, xs.size * width), np.nan)
        for (xv, yv), counts in cells.items():
            i, j = int(np.flatnonzero(ys == yv)[0]), int(np.flatnonzero(xs == xv)[0])
            for c in range(width):
                if counts:
                    image[i, j * width + c] = counts[c * len(counts) // width][1]
        top = int(np.nanmax(image)) if np.isfinite(image).any() else 1
        cmap = ListedColormap([_band_colour(n, top) for n in range(top + 1)])
        norm = BoundaryNorm(np.arange(-0.5, top + 1.5), cmap.N)
        shown = ax.imshow(image, origin="lower", aspect="auto", cmap=cmap, norm=norm,
                          extent=(-0.5, xs.size - 0.5, -0.5, ys.size - 0.5))
        for (xv, yv), counts in cells.items():
            i, j = int(np.flatnonzero(ys == yv)[0]), int(np.flatnonzero(xs == xv)[0])
            for c, (seed, n) in enumerate(counts):
                cx = j - 0.5 + (c + 0.5) / len(counts)
                colour = _text_colour(shown, n)
                ax.text(cx, i + 0.08, "-" if not np.isfinite(n) else f"{int(n)}", ha="center", va="center",
                        fontsize=11, color=colour, fontweight="bold")
                ax.text(cx, i - 0.25, seed, ha="center", va="center", fontsize=7, color=colour)
                if c:
                    ax.plot([j - 0.5 + c / len(counts)] * 2, [i - 0.5, i + 0.5], color="white", lw=0.8)
        for i, yv in enumerate(ys):
            for j, xv in enumerate(xs):
                if (xv, yv) not in cells:
                    ax.text(j, i, "no runs", ha="center", va="center", fontsize=7, color="0.5")
        for pos in np.arange(0.5, xs.size - 0.5):
            ax.axvline(pos, color="k", lw=1.5)
        for pos in np.arange(0.5, ys.size - 0.5):
            ax.axhline(pos, color="k", lw=1.5)
        ax.set_xticks(range(xs.size), _tick_labels(x, xs))
        ax.set_yticks(range(ys.size), _tick_labels(y, ys))
        ax.set_xlabel(phase_axis_label(x))
        ax.set_ylabel(phase_axis_label(y))
        cbar = fig.colorbar(shown, ax=ax, ticks=range(top + 1))
        cbar.set_label(f"{species.upper()}-bands in the final state (bands, whole numbers)")
        ax.set_title(f"{species.upper()}-bands, each seed (s1, s2, ...) in its own column")
    fig.suptitle((title or f"number of bands in the final state{_over(axes)}") + f"\n({what})", fontsize=10)
    return _save(fig, path)


def _sort_key(value):
    return (0, float(value)) if isinstance(value, (int, float, np.integer, np.floating)) else (1, str(value))


def _band_colour(n: int, top: int):
    """The colour of a count of n bands on a scale from 0 to ``top`` (viridis, one colour per count)."""
    from matplotlib import colormaps

    return colormaps["viridis"](n / max(top, 1))


def plot_phase_cap_layer(table, path, title: str | None = None, axes=("drum_length", "contrast")) -> Path:
    """Heat map of the mean volume share of S in the end caps' contact layer over the two ``axes``
    (x, y), from ``phase_cap_layer``; each cell annotated with the caps called S, L and mixed
    (two caps per run), the share and the number of seeds; the bed's own share (the value of a
    mixed bed) is marked on the colour bar."""
    axes = _phase_axes(table, axes)

    def label(row):
        share = row.cap_s_share_mean
        s = f"share {share:.2f}" if np.isfinite(share) else "share: -"
        text = f"S {row.n_caps_s} / L {row.n_caps_l} / mixed {row.n_caps_mixed}\n{s}\nn={row.n_seeds}"
        return text + (f"\n({row.n_caps_none} caps not called)" if row.n_caps_none else "")

    bed = np.asarray(table["cap_s_share_bed"], dtype=float) if "cap_s_share_bed" in table else np.array([])
    bed = bed[np.isfinite(bed)]
    ref = float(np.mean(bed)) if bed.size else None
    # white = the bed's own share (what a mixed layer has), blue towards L, orange towards S
    cmap = LinearSegmentedColormap.from_list("cap_share", [LARGE_COLOUR, "white", SMALL_COLOUR])
    norm = TwoSlopeNorm(vcenter=ref, vmin=0.0, vmax=1.0) if ref is not None and 0 < ref < 1 else Normalize(0.0, 1.0)
    fig = _figure(8.0, 5.5)
    ax = fig.add_subplot()
    cbar_label = "S volume share in the cap contact layer (dimensionless)"
    if ref is not None:
        cbar_label += f"\nblack line: the bed's share, {ref:.2f}"
    _, cbar = _heatmap(ax, fig, table, "cap_s_share_mean", cbar_label, cmap=cmap, annotate=label, axes=axes,
                       fontsize=6.5, norm=norm)
    if ref is not None:
        cbar.ax.axhline(ref, color="k", lw=1.5)
    ax.set_title(title or f"end-cap layer{_over(axes)}\n(colour: S volume share; text: caps called S / L / mixed)")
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


def _view_rects(ds, pos_m, radius_m) -> dict:
    """The rectangle (u0, u1, v0, v1) in m that each 3-D view shows: the drum's cross-section
    along the axis, its length by its diameter from the side, with a margin."""
    r_d = float(ds.attrs.get("drum_radius", np.abs(pos_m[:, :2]).max() + radius_m.max()))
    length = float(ds.attrs["drum_length"])
    pad = 0.05 * r_d
    return {"axis": (-r_d - pad, r_d + pad, -r_d - pad, r_d + pad),
            "side": (-pad, length + pad, -r_d - pad, r_d + pad)}


def plot_drum_3d(ds, path, snapshot=None, title: str | None = None, renderer: str = "auto",
                 height_px: int = 480) -> dict:
    """The drum at one snapshot as in the paper's Fig. 1b: every grain a sphere of its own radius,
    small orange and large blue, seen along the axis (from the right cap: x across, y up) and
    from the side (z across from the left cap, y up), axes in cm.

    ``renderer``: "ovito" (OVITO's Tachyon ray tracer, ``bandsim.render``), "matplotlib" (grains
    as circles to scale, the nearer in front) or "auto" (OVITO where it can render, else
    matplotlib). ``snapshot``: None (the last), an index, or revolutions. Returns {"path",
    "renderer" (the one used, with its version), "seconds" (of the rendering), "snapshot_rotation"}."""
    import time

    from . import render

    i = _snapshot(ds, snapshot)
    pos = ds["snapshot_position"].isel(snapshot=i).transpose("grain", "xyz").values.astype(float)
    radius = ds["grain_radius"].values.astype(float)
    species = ds["grain_species"].values.astype(int)
    rects = _view_rects(ds, pos, radius)
    start = time.perf_counter()
    images, used = None, "matplotlib"
    if renderer in ("auto", "ovito"):
        try:
            images = render.ovito_views(pos, radius, species, rects, colours=(SMALL_COLOUR, LARGE_COLOUR),
                                        height_px=height_px)
            used = f"OVITO {render.ovito_version()} (Tachyon)"
        except render.RendererUnavailable:
            if renderer == "ovito":
                raise
    elif renderer != "matplotlib":
        raise ValueError(f"renderer = {renderer!r}; allowed: auto, ovito, matplotlib")
    widths = [rects[v][1] - rects[v][0] for v in ("axis", "side")]
    height = rects["axis"][3] - rects["axis"][2]
    fig = _figure(min(18.0, 2.0 + 4.2 * sum(widths) / height), 5.0)
    grid = fig.add_gridspec(1, 2, width_ratios=widths, wspace=0.12)
    colours = np.where(species == 0, SMALL_COLOUR, LARGE_COLOUR)
    r_d = 100 * float(ds.attrs.get("drum_radius", (height / 2) / 1.05))
    length = 100 * float(ds.attrs["drum_length"])
    for col, (view, label) in enumerate((("axis", "along the axis (x across)"),
                                         ("side", "from the side (axial position z across)"))):
        ax = fig.add_subplot(grid[0, col])
        u0, u1, v0, v1 = (100 * c for c in rects[view])
        u, v = render.VIEWS[view]["u"], render.VIEWS[view]["v"]
        if images is not None:
            ax.imshow(images[view], extent=(u0, u1, v0, v1), origin="upper", interpolation="antialiased")
        else:  # depth: distance from the viewer (right cap for the axis view, x = -inf for the side)
            depth = -pos[:, 2] if view == "axis" else pos[:, 0]
            _grains(ax, 100 * pos[:, u], 100 * pos[:, v], 100 * radius, colours, depth)
        if view == "axis":
            ax.add_patch(Circle((0, 0), r_d, fill=False, edgecolor="0.3", lw=0.8))
            ax.set_xlabel("x (cm)")
        else:
            ax.add_patch(Rectangle((0, -r_d), length, 2 * r_d, fill=False, edgecolor="0.3", lw=0.8))
            ax.set_xlabel("axial position z (cm)")
        ax.set_xlim(u0, u1)
        ax.set_ylim(v0, v1)
        ax.set_aspect("equal")
        if col == 0:
            ax.set_ylabel("height y (cm)")
        ax.set_title(label, fontsize=9)
    rev = float(ds["snapshot_rotation"].values[i])
    seconds = time.perf_counter() - start
    fig.suptitle(title or f"drum at {rev:.4g} revolutions: {species.size:,} grains as spheres to scale "
                          f"(small: orange, large: blue)", fontsize=10)
    fig.text(0.99, 0.01, f"rendered with {used}", ha="right", va="bottom", fontsize=6, color="0.4")
    _save(fig, path)
    return {"path": str(path), "renderer": used, "seconds": seconds, "snapshot_rotation": rev}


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


def plot_ratio_spectrum(ratio, path, title: str | None = None, periods=(2.0, 10.0)) -> Path:
    """The comparative test per cell (``analysis.ratio_spectrum``): log2 of the contrast runs' mean
    c_s(z, t) spectrum over the controls', against period (rev) across and wavenumber (cycles/m)
    up; cells at or above the 1 % threshold outlined, the band ``periods`` (rev) shaded."""
    r = ratio["ratio"].transpose("wavenumber", "frequency")
    f = ratio["frequency"].values
    keep = f > 0
    k = ratio["wavenumber"].values
    values = np.log2(np.clip(r.values[:, keep], 1e-6, None))
    fig = _figure(7.5, 5.0)
    ax = fig.add_subplot()
    lim = max(1.0, float(np.nanmax(np.abs(values)))) if np.isfinite(values).any() else 1.0
    mesh = ax.pcolormesh(f[keep], k, values, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -lim, lim), shading="nearest",
                         rasterized=True)
    sig = ratio["significant"].transpose("wavenumber", "frequency").values[:, keep].astype(float)
    if sig.any():
        ax.contour(f[keep], k, sig, levels=[0.5], colors="k", linewidths=0.8)
    lo, hi = sorted(periods)
    ax.axvspan(1.0 / hi, 1.0 / lo, color="0.5", alpha=0.12, lw=0)
    ax.set_xscale("log")
    ticks = [t for t in (0.5, 1, 2, 3, 5, 10, 20) if f[keep].min() <= 1.0 / t <= f[keep].max()]
    ax.set_xticks([1.0 / t for t in ticks], [f"{t:g}" for t in ticks])
    ax.set_xlabel("period (revolutions; frequency on a log scale)")
    ax.set_ylabel("axial wavenumber |k| (cycles per metre)")
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label("log2(contrast / control) of the c_s(z, t) power (dimensionless)")
    a = ratio.attrs
    ax.set_title(title or (f"contrast runs ({a.get('n_contrast')}) over controls ({a.get('n_control')}), "
                           f"{a.get('window_from_rev', 0):.3g}-{a.get('window_to_rev', 0):.3g} rev\n"
                           f"outlined: ratio above the 1 % threshold {a.get('threshold', float('nan')):.2f}; "
                           f"shaded: periods {lo:g}-{hi:g} rev"), fontsize=9)
    return _save(fig, path)


def plot_descriptors(series, spectra, path, title: str | None = None, periods=(2.0, 10.0)) -> Path:
    """The paper's descriptors (``analysis.descriptor_series``) against revolutions, and their
    Welch spectra (``analysis.descriptor_spectra``) against period: the partial Delta_seg halves;
    each band's centre (L-bands, solid) and width (S-bands, solid; the other descriptor dashed)."""
    fig = _figure(11.0, 7.5)
    fig.subplots_adjust(hspace=0.35, wspace=0.25)
    r = series["rotation"].to_numpy(float)
    band_cols = [c for c in series.columns if c.startswith("band") and c.endswith("_centre_m")]
    ax = fig.add_subplot(2, 2, 1)
    for h, colour in (("left", "tab:blue"), ("right", "tab:red")):
        ax.plot(r, series[f"delta_seg_{h}_paper"], color=colour, lw=0.8, label=rf"$\Delta^{{seg}}_{{{h}}}$ (1/l)")
    ax.set_xlabel("time (revolutions)")
    ax.set_ylabel(r"partial $\Delta^{seg}$ (dimensionless)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 2, 3)
    for n, c in enumerate(band_cols):
        name = c[: -len("_centre_m")]
        colour = BAND_COLOURS[n % len(BAND_COLOURS)]
        centre = 100 * (series[c] - series[c].mean())
        width = 100 * (series[f"{name}_width_m"] - series[f"{name}_width_m"].mean())
        moving, breathing = ("-", "--") if name.endswith("_L") else ("--", "-")
        ax.plot(r, centre, color=colour, lw=0.8, ls=moving, label=f"{name}: centre")
        ax.plot(r, width, color=colour, lw=0.8, ls=breathing, label=f"{name}: width")
    ax.set_xlabel("time (revolutions)")
    ax.set_ylabel("band centre and width about their means (cm)")
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    period = spectra["period_rev"].to_numpy(float)
    keep = np.isfinite(period) & (period > 0)
    lo, hi = sorted(periods)
    for row, cols, unit, scale in ((0, ["delta_seg_left_paper", "delta_seg_right_paper"], "1/rev", 1.0),
                                   (1, [c for c in spectra.columns if c.startswith("band")], "cm^2 rev", 1e4)):
        ax = fig.add_subplot(2, 2, 2 + 2 * row)
        for n, c in enumerate(cols):
            colour = ("tab:blue", "tab:red")[n] if row == 0 else BAND_COLOURS[(n // 2) % len(BAND_COLOURS)]
            ls = "-" if row == 0 or c.endswith("_centre_m") == ("_L_" in c) else "--"
            ax.plot(period[keep], scale * spectra[c].to_numpy(float)[keep], color=colour, ls=ls, lw=0.9, label=c)
        ax.axvspan(lo, hi, color="0.5", alpha=0.12, lw=0)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("period (revolutions)")
        ax.set_ylabel(f"power spectral density ({unit})" if row else "power spectral density (rev)")
        ax.grid(alpha=0.3, which="both")
        if row == 0:
            ax.legend(fontsize=7)
    fig.suptitle(title or "the paper's descriptors and their spectra (shaded: the measure's periods)")
    return _save(fig, path)


def plot_core_map(maps, path, title: str | None = None) -> Path:
    """Cross-section maps of the small beads' volume share (``analysis.core_map``): one row per
    time, the L-band slices and the S-band slices side by side, white at the bed's own share."""
    times = maps["time"].values
    bed = float(maps.attrs["bed_s_share"])
    cmap = LinearSegmentedColormap.from_list("s_share", [LARGE_COLOUR, "white", SMALL_COLOUR])
    norm = TwoSlopeNorm(vcenter=bed, vmin=0.0, vmax=1.0) if 0 < bed < 1 else Normalize(0.0, 1.0)
    fig = _figure(8.0, 3.4 * len(times) + 0.6)
    fig.subplots_adjust(hspace=0.5, wspace=0.35)
    x = 100 * maps["x"].values
    r_d = 100 * float(maps.attrs["drum_radius"])
    mesh = None
    for i, t in enumerate(times):
        for j, band in enumerate(maps["band"].values):
            ax = fig.add_subplot(len(times), 2, 2 * i + j + 1)
            m = maps.sel(time=t, band=band)
            mesh = ax.pcolormesh(x, x, m["s_share"].values, cmap=cmap, norm=norm, shading="nearest")
            ax.add_patch(Circle((0, 0), r_d, fill=False, edgecolor="0.3", lw=0.8))
            ax.set_aspect("equal")
            ax.set_xlim(-1.05 * r_d, 1.05 * r_d)
            ax.set_ylim(-1.05 * r_d, 1.05 * r_d)
            ax.set_xlabel("x (cm)")
            ax.set_ylabel("height y (cm)")
            idx = float(m["core_index"])
            span = (f"{float(maps['snapshot_rev_from'].sel(time=t)):.3g}-"
                    f"{float(maps['snapshot_rev_to'].sel(time=t)):.3g}")
            mixed = "" if bool(maps["banded"].sel(time=t)) else ", bed mixed"
            ax.set_title(f"{t:g} rev (snapshots {span}): {band}-band slices ({int(m['n_slices'])})\n"
                         f"1 - <r>_S/<r>_L = {idx:.3f}{mixed}", fontsize=7)
    cbar = fig.colorbar(mesh, ax=fig.axes, shrink=0.6)
    cbar.set_label(f"small beads' volume share (dimensionless; white: the bed's {bed:.2f})")
    fig.suptitle(title or "radial core: small beads' share over the cross-section, by kind of band")
    return _save(fig, path)
