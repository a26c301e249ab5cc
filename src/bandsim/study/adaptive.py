"""Adaptive studies: rounds that add seeds where a call is undecided and cells where neighbours disagree.

An adaptive study (``design: adaptive``, docs/study.md) starts from a product grid
drum_lengths x contrasts x seeds (round 0). After each round the workflow tabulates every cell
(``cell_table``: the oscillation call against the cell's equal-friction control, with its interval
and study-wide corrected p, and the band counts of its seeds) and plans the next round
(``plan_round``, a pure function of that table, the earlier rounds and the settings):

* seeds: a cell whose call is undecided (its corrected p above its look's call level and at or
  below ``undecided_p_upper``, or, with ``ratio_threshold`` set, the 95 % interval of its ratio
  containing that ratio) gets ``seeds_per_look`` more seeds, and its control as many as the cell
  then has; so does a cell whose band counts differ between its seeds; never beyond ``max_seeds``;
* boundaries: between two neighbouring cells (same length, next contrast; same contrast, next
  length) whose oscillation calls or band counts differ, the midpoint (geometric in contrast,
  arithmetic in length) is added with the starting seeds, and the control (contrast 1) of a new
  length; only while the gap is at least twice the finest step (``min_log_contrast_step``,
  ``min_length_step``);
* stop: at ``max_rounds``, when the budget (runs or estimated core-hours, the starting grid
  included) cannot take the next planned run, or when nothing is undecided and no boundary can be
  refined. The plan says which (``stop``).

Repeated looks: a cell is looked at after every round, and a look after its data grew (its own
runs or its control's) is a new test. Its j-th test calls at ``call_level / 2**j`` (a spending
rule: the levels of all its looks sum to less than ``call_level``, however many rounds there
are), on a p already corrected over the study's cells (Holm), so the chance that a
non-oscillating cell is ever called, over all its rounds, stays below ``call_level``. A cell is
undecided while its p lies between its look's level and ``undecided_p_upper``; a boundary is
refined only between a called cell and a not-called one (a control counts as not called).

The round files (results/<study>/rounds/round_<k>.yaml) hold each added run's length, contrast,
seed and reason; a user may edit them before the next round runs. Units: SI (m).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import yaml

from ..atomic import write_text
from .config import StudyError
from .design import EQUAL_FRICTION, run_id

ROUNDS_DIR = "rounds"
ROUND_PATTERN = re.compile(r"round_(\d+)\.yaml$")
ROUNDS_COLUMNS = ["round", "run_id", "drum_length", "contrast", "seed", "reason", "kind", "estimated_core_hours"]
CALL_COLUMNS = ["drum_length", "contrast", "n_seeds", "seeds", "is_control", "ratio", "ci_low", "ci_high",
                "p_value", "p_adjusted", "called", "n_bands_mode", "n_bands_min", "n_bands_max"]
STOP_REASONS = {
    "max_rounds": "the maximum number of rounds is reached",
    "budget": "the budget cannot take the next planned run",
    "decided": "nothing is undecided and no boundary can be refined further",
}
CONTRAST_DIGITS = 3  # significant digits of an added contrast (readable ids: c0.707)
LENGTH_QUANTUM = 1e-4  # m: an added length is rounded to 0.1 mm


# ---- settings ----------------------------------------------------------------------------------
def settings(study: dict) -> dict:
    """The adaptive section of a validated study, with the starting grid's seeds, lengths, contrasts."""
    out = dict(study["adaptive"])
    out["start_seeds"] = [int(s) for s in study["seeds"]]
    out["drum_lengths"] = [float(v) for v in study["drum_lengths"]]
    out["contrasts"] = [float(v) for v in study["contrasts"]]
    return out


def look_level(s: dict, look: int = 1) -> float:
    """The call level of a cell's ``look``-th test: call_level / 2**look (the levels of all its
    looks sum to less than call_level, however many it gets)."""
    return float(s["call_level"]) / 2.0 ** int(look)


def budget_units(s: dict) -> tuple[str, float]:
    """('runs', N) or ('core_hours', H)."""
    (unit, value), = s["budget"].items()
    return unit, float(value)


def check_settings(study: dict, start_cost: float) -> None:
    """Checks the schema cannot make, before any job: StudyError naming the key, its value and
    the allowed range. ``start_cost``: the starting grid's cost in the budget's unit."""
    s = settings(study)
    if not any(math.isclose(c, EQUAL_FRICTION) for c in s["contrasts"]):
        raise StudyError(f"invalid study config: contrasts: {s['contrasts']} lacks the control contrast 1.0; "
                         "allowed: a list holding 1.0 (an adaptive study calls each cell against its control)")
    n0 = len(s["start_seeds"])
    if s["max_seeds"] < n0:
        raise StudyError(f"invalid study config: adaptive.max_seeds: {s['max_seeds']} is below the starting "
                         f"grid's {n0} seeds; allowed: >= {n0}")
    if not s["undecided_p_upper"] > s["call_level"]:
        raise StudyError(f"invalid study config: adaptive.undecided_p_upper: {s['undecided_p_upper']} is not above "
                         f"adaptive.call_level ({s['call_level']}); allowed: ({s['call_level']}, 1]")
    unit, value = budget_units(s)
    if value < start_cost:
        shown = f"{start_cost:.0f} runs" if unit == "runs" else f"{start_cost:.3g} estimated core-hours"
        raise StudyError(f"invalid study config: adaptive.budget.{unit}: {value:g} is below the starting grid's "
                         f"{shown}; allowed: >= {start_cost:.4g}")


# ---- round files -------------------------------------------------------------------------------
def rounds_dir(results) -> Path:
    return Path(results) / ROUNDS_DIR


def round_path(results, k: int) -> Path:
    return rounds_dir(results) / f"round_{int(k)}.yaml"


def round_files(results) -> list[Path]:
    """The study's round files, by round number: round 0, 1, ... as long as they follow one
    another, up to the first that says stop (a later file, left from before a round was planned
    again, is not the study's)."""
    folder = rounds_dir(results)
    if not folder.is_dir():
        return []
    found = dict((int(m.group(1)), p) for p in folder.iterdir() if (m := ROUND_PATTERN.fullmatch(p.name)))
    out, k = [], 0 if 0 in found else 1
    while k in found:
        out.append(found[k])
        if k > 0 and read_round(found[k]).get("stop"):
            break
        k += 1
    return out


def read_round(path) -> dict:
    """A round file: {round, runs: [{run_id, drum_length, contrast, seed, reason, kind}], stop}.
    StudyError naming the file and the entry when an edit broke it."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise StudyError(f"round file {path}: not valid YAML: {exc}") from None
    runs = data.get("runs") or []
    if not isinstance(runs, list):
        raise StudyError(f"round file {path}: runs: must be a list of runs")
    out = []
    for i, entry in enumerate(runs):
        try:
            length, contrast, seed = float(entry["drum_length"]), float(entry["contrast"]), int(entry["seed"])
        except (KeyError, TypeError, ValueError):
            raise StudyError(f"round file {path}: runs[{i}]: needs drum_length (m, > 0), contrast (> 0) and seed "
                             f"(integer >= 0); got {entry!r}") from None
        if not (length > 0 and contrast > 0 and seed >= 0):
            raise StudyError(f"round file {path}: runs[{i}]: drum_length {length}, contrast {contrast}, seed {seed}; "
                             "allowed: drum_length > 0, contrast > 0, seed >= 0")
        out.append(dict(entry, drum_length=length, contrast=contrast, seed=seed,
                        run_id=run_id(length, contrast, seed), reason=str(entry.get("reason", "added by hand")),
                        kind=str(entry.get("kind", "edited"))))
    return dict(data, round=int(data.get("round", _round_number(path))), runs=out, stop=data.get("stop"))


def _round_number(path) -> int:
    m = ROUND_PATTERN.fullmatch(Path(path).name)
    return int(m.group(1)) if m else -1


ROUND_HEADER = ("# One round of an adaptive study: the runs it adds (length m, contrast mu_SS/mu_LL, seed) and\n"
                "# why. Edit it before the round runs (add, remove or change runs); stop: says why the study\n"
                "# ends here. Written by the planner (bandsim.study.adaptive.plan_round).\n")


def write_round(path, plan: dict) -> None:
    """Write a round file atomically (``ROUND_HEADER`` then the plan as YAML)."""
    plan = dict(plan)
    plan["runs"] = [{k: r[k] for k in ("run_id", "drum_length", "contrast", "seed", "kind", "reason")}
                    for r in plan["runs"]]
    write_text(Path(path), ROUND_HEADER + yaml.safe_dump(_plain(plan), sort_keys=False, width=110))


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def start_round(study: dict) -> dict:
    """Round 0: the starting grid, every run with the reason ``starting grid``."""
    s = settings(study)
    runs = [dict(run_id=run_id(l, c, seed), drum_length=l, contrast=c, seed=seed, kind="start",
                 reason="starting grid")
            for l in s["drum_lengths"] for c in s["contrasts"] for seed in s["start_seeds"]]
    return dict(round=0, runs=runs, stop=None)


# ---- the cells' calls --------------------------------------------------------------------------
def holm(p_values) -> np.ndarray:
    """Holm's step-down adjusted p-values (NaN stays NaN): the family is the finite ones."""
    p = np.asarray(p_values, dtype=float)
    out = np.full(p.shape, np.nan)
    idx = np.flatnonzero(np.isfinite(p))
    if idx.size:
        order = idx[np.argsort(p[idx], kind="stable")]
        m = order.size
        adj = np.maximum.accumulate((m - np.arange(m)) * p[order])
        out[order] = np.minimum(adj, 1.0)
    return out


def _cell_key(length, contrast) -> tuple:
    return (round(float(length), 9), float(f"{float(contrast):.9g}"))


def cell_table(metrics: list[dict], call_level: float, band_suffix: str = "_paper", run_files: dict | None = None):
    """One row per cell (CALL_COLUMNS) from the runs' metrics.json dicts.

    The oscillation call of a cell against the control at its length (contrast 1). With
    ``run_files`` (run id -> its cs.nc; the metrics then carry run_id): the study-wide
    comparative test of the summary (bandsim.analysis.summary.oscillation_by_cell, measure
    "comparative": three components, between-seed variance pooled over the study, Holm over
    components and cells), its ratio, interval, p, p_adjusted and called. Without: the
    single-component test on the stored band powers (bandsim.analysis.comparative_oscillation:
    ratio, its 95 % interval, one-sided p), Holm-corrected over the study's cells with a control
    (p_adjusted); called = p_adjusted <= ``call_level``. A control has no call (NaN, called
    False); a cell without a control neither. Band counts: the total (L + S, ``band_suffix``
    "_paper" or "" for every band) of each seed, their mode, minimum and maximum."""
    import pandas as pd

    from ..analysis import comparative_oscillation

    cells: dict[tuple, list[dict]] = {}
    for m in metrics:
        axes = m.get("axes") or {}
        cells.setdefault(_cell_key(axes.get("drum_length", m.get("drum_length")), axes.get("contrast")), []).append(m)
    controls = {k[0]: v for k, v in cells.items() if math.isclose(k[1], EQUAL_FRICTION)}
    rows = []
    for (length, contrast), runs in sorted(cells.items()):
        runs = sorted(runs, key=lambda m: int((m.get("axes") or {}).get("seed", m.get("seed", 0))))
        seeds = [int((m.get("axes") or {}).get("seed", m.get("seed", 0))) for m in runs]
        is_control = math.isclose(contrast, EQUAL_FRICTION)
        row = dict(drum_length=length, contrast=contrast, n_seeds=len(set(seeds)),
                   seeds=" ".join(str(s) for s in seeds), is_control=is_control, ratio=math.nan, ci_low=math.nan,
                   ci_high=math.nan, p_value=math.nan)
        if not is_control and length in controls:
            res = comparative_oscillation(runs, controls[length])
            row.update(ratio=res["ratio"], ci_low=res["ci_low"], ci_high=res["ci_high"], p_value=res["p_value"])
        counts = []
        for m in runs:
            s_, l_ = m.get(f"n_s_bands{band_suffix}"), m.get(f"n_l_bands{band_suffix}")
            counts.append(s_ + l_ if s_ is not None and l_ is not None else math.nan)
        finite = [int(c) for c in counts if np.isfinite(c)]
        row.update(n_bands_mode=float(max(sorted(set(finite)), key=finite.count)) if finite else math.nan,
                   n_bands_min=float(min(finite)) if finite else math.nan,
                   n_bands_max=float(max(finite)) if finite else math.nan)
        rows.append(row)
    table = pd.DataFrame(rows, columns=[c for c in CALL_COLUMNS if c not in ("p_adjusted", "called")])
    table["p_adjusted"] = holm(table["p_value"].to_numpy(float))
    table["called"] = table["p_adjusted"].le(call_level).fillna(False).astype(bool)
    if run_files is not None:
        table = _study_wide_calls(table, metrics, run_files)
    return table[CALL_COLUMNS]


def _study_wide_calls(table, metrics: list[dict], run_files: dict):
    """``table`` with the oscillation columns of the summary's study-wide comparative test."""
    import pandas as pd

    from ..analysis.summary import oscillation_by_cell

    rows = [dict(run_id=m["run_id"], seed=int(m["axes"]["seed"]), drum_length=float(m["axes"]["drum_length"]),
                 contrast=float(m["axes"]["contrast"]), oscillating=m.get("oscillating"),
                 oscillation_period_rotations=m.get("oscillation_period_rotations")) for m in metrics]
    df = pd.DataFrame(rows)
    keys = [_cell_key(l, c) for l, c in zip(df["drum_length"], df["contrast"])]
    control_ids = {}
    for rid, (length, _) in zip(df["run_id"], keys):
        control_ids[rid] = [r for r, k in zip(df["run_id"], keys) if k == (length, EQUAL_FRICTION) and r != rid]
    for rid, key in zip(df["run_id"], keys):
        if math.isclose(key[1], EQUAL_FRICTION):
            control_ids[rid] = []
    osc = oscillation_by_cell(df, ["drum_length", "contrast"], "comparative", control_ids,
                              {r: str(run_files[r]) for r in df["run_id"]})
    by_key = {_cell_key(r.drum_length, r.contrast): r for r in osc.itertuples(index=False)}
    table = table.copy()
    for col in ("ratio", "ci_low", "ci_high", "p_value", "p_adjusted"):
        table[col] = [float(getattr(by_key[_cell_key(l, c)], col)) if getattr(by_key[_cell_key(l, c)], col)
                      is not None else math.nan for l, c in zip(table["drum_length"], table["contrast"])]
    table["called"] = [bool(by_key[_cell_key(l, c)].called) for l, c in zip(table["drum_length"], table["contrast"])]
    table.loc[table["is_control"], ["ratio", "ci_low", "ci_high", "p_value", "p_adjusted"]] = math.nan
    table.loc[table["is_control"], "called"] = False
    return table


# ---- the planner -------------------------------------------------------------------------------
def _label(length, contrast) -> str:
    return run_id(length, contrast, 0).rsplit("_s", 1)[0]


def _geometric_midpoint(c1: float, c2: float) -> float:
    return float(f"{math.sqrt(c1 * c2):.{CONTRAST_DIGITS}g}")


def _length_midpoint(l1: float, l2: float) -> float:
    return round(0.5 * (l1 + l2) / LENGTH_QUANTUM) * LENGTH_QUANTUM


def _neighbours(keys: list[tuple]):
    """Pairs of neighbouring cells: along contrast at each length, along length at each contrast."""
    by_length: dict[float, list[float]] = {}
    by_contrast: dict[float, list[float]] = {}
    for l, c in keys:
        by_length.setdefault(l, []).append(c)
        by_contrast.setdefault(c, []).append(l)
    for l, cs in sorted(by_length.items()):
        cs = sorted(cs)
        for a, b in zip(cs, cs[1:]):
            yield "contrast", (l, a), (l, b)
    for c, ls in sorted(by_contrast.items()):
        ls = sorted(ls)
        for a, b in zip(ls, ls[1:]):
            yield "length", (a, c), (b, c)


def looks(history: list[dict]) -> dict[tuple, int]:
    """cell -> how many different tests it has had: the rounds (from the one that added it) in
    which it or its control (contrast 1 at its length) gained runs. A look at unchanged data is
    the same test again and spends nothing."""
    gained: dict[tuple, set[int]] = {}
    for plan in history:
        for r in plan["runs"]:
            gained.setdefault(_cell_key(r["drum_length"], r["contrast"]), set()).add(int(plan["round"]))
    out = {}
    for key, rounds in gained.items():
        control = gained.get(_cell_key(key[0], EQUAL_FRICTION), set())
        out[key] = len({r for r in rounds | control if r >= min(rounds)})
    return out


def decisions(table, s: dict, history: list[dict] | None = None) -> dict[tuple, dict]:
    """cell -> {state: called / not called / undecided / control / no control, call (True, False
    or None while undecided or without a test), why, level (this look's call level), looks, bands,
    bands_differ, bands_range, n_seeds, is_control}.

    A cell at its j-th look is called at ``look_level(s, j)``, and stays called (a cell named in
    an earlier plan's ``called``: the spending rule bounds the chance of a false call at any
    look); it stays undecided while its p_adjusted lies above that and at or below
    undecided_p_upper (or, with ratio_threshold, while its ratio interval contains it) and it
    has fewer than max_seeds seeds; past that it is not called."""
    n_looks = looks(history or [])
    earlier = {_cell_key(*c) for plan in (history or []) for c in (plan.get("called") or [])}
    upper, thr, max_seeds = float(s["undecided_p_upper"]), s.get("ratio_threshold"), int(s["max_seeds"])
    out = {}
    for row in table.itertuples(index=False):
        key = _cell_key(row.drum_length, row.contrast)
        j = max(1, n_looks.get(key, 1))
        level = look_level(s, j)
        p = float(row.p_adjusted)
        why = []
        if key in earlier and not bool(row.is_control):
            out[key] = dict(state="called", call=True, undecided=False, why="called at an earlier look", level=level,
                            looks=j, bands=row.n_bands_mode,
                            bands_differ=bool(np.isfinite(row.n_bands_min) and row.n_bands_min != row.n_bands_max),
                            bands_range=(row.n_bands_min, row.n_bands_max), n_seeds=int(row.n_seeds),
                            is_control=False)
            continue
        if np.isfinite(p) and level < p <= upper:
            why.append(f"p_adjusted {p:.3g} in ({level:.3g}, {upper:g}] at look {j}")
        if np.isfinite(p) and thr is not None and np.isfinite(row.ci_low) and row.ci_low < thr < row.ci_high:
            why.append(f"ratio interval [{row.ci_low:.3g}, {row.ci_high:.3g}] contains {thr:g}")
        if bool(row.is_control):
            state, call = "control", False
        elif not np.isfinite(p):
            state, call = "no control", None
        elif p <= level and not why:
            state, call = "called", True
        elif why and int(row.n_seeds) < max_seeds:
            state, call = "undecided", None
        else:
            state, call = "not called", False
        differ = bool(np.isfinite(row.n_bands_min) and row.n_bands_min != row.n_bands_max)
        out[key] = dict(state=state, call=call, undecided=state == "undecided", why="; ".join(why), level=level,
                        looks=j, bands=row.n_bands_mode, bands_differ=differ,
                        bands_range=(row.n_bands_min, row.n_bands_max), n_seeds=int(row.n_seeds),
                        is_control=bool(row.is_control))
    return out


def decision_table(table, s: dict, history: list[dict]):
    """The cell table with the planner's columns: looks, look_level, state (docs/study.md)."""
    dec = decisions(table, s, history)
    out = table.copy()
    keys = [_cell_key(l, c) for l, c in zip(table["drum_length"], table["contrast"])]
    out["looks"] = [dec[k]["looks"] for k in keys]
    out["look_level"] = [dec[k]["level"] for k in keys]
    out["state"] = [dec[k]["state"] for k in keys]
    return out


def plan_round(table, history: list[dict], s: dict, cost, k: int) -> dict:
    """The plan of round ``k`` (>= 1): {round, runs: [{run_id, drum_length, contrast, seed, kind,
    reason}], stop: None or {reason, text}, spent, budget, left_out, called (the cells called so
    far, [length, contrast]: they stay called)}.

    ``table``: ``cell_table`` of every run so far (the columns CALL_COLUMNS; a table of the
    study-wide test with the same columns serves as well); ``history``: the earlier rounds'
    plans (round 0 first); ``s``: ``settings``; ``cost(drum_length, contrast, seed)``: one run's
    cost in the budget's unit. Pure: reads nothing, writes nothing."""
    unit, budget = budget_units(s)
    have: dict[tuple, set[int]] = {}
    for plan in history:
        for r in plan["runs"]:
            have.setdefault(_cell_key(r["drum_length"], r["contrast"]), set()).add(int(r["seed"]))
    spent = sum(cost(r["drum_length"], r["contrast"], r["seed"]) for plan in history for r in plan["runs"])
    base = dict(round=int(k), spent={unit: float(spent)}, budget={unit: budget})
    dec = decisions(table, s, history)
    base["called"] = [[key[0], key[1]] for key, d in sorted(dec.items()) if d["state"] == "called"]
    if k > int(s["max_rounds"]):
        return dict(base, runs=[], left_out=0, stop=dict(reason="max_rounds", text=(
            f"stopped before round {k}: {STOP_REASONS['max_rounds']} (max_rounds {s['max_rounds']})")))
    groups: list[list[dict]] = []  # each added together or not at all (a new cell and its control)
    planned: dict[tuple, set[int]] = {key: set(v) for key, v in have.items()}

    def new_seeds(key, n):
        used = planned.setdefault(key, set())
        start = max(max(used, default=-1), max(s["start_seeds"])) + 1
        out = list(range(start, start + n))
        used.update(out)
        return out

    def entry(key, seed, kind, reason):
        return dict(run_id=run_id(key[0], key[1], seed), drum_length=key[0], contrast=key[1], seed=int(seed),
                    kind=kind, reason=reason)

    # boundaries: between a called and a not-called neighbour (a control counts as not called; an
    # undecided cell as neither: it gets seeds first); between neighbouring lengths whose band
    # counts differ, the new length's control (every length has one, so one chain of lengths)
    step_c, step_l = float(s["min_log_contrast_step"]), float(s["min_length_step"])
    for axis, a, b in _neighbours(sorted(dec)):
        da, db = dec[a], dec[b]
        reasons, bands_only = [], False
        if {da["call"], db["call"]} == {True, False}:
            on, off = (a, b) if da["call"] else (b, a)
            reasons.append(f"oscillation called at {_label(*on)}, not at {_label(*off)}")
        if (axis == "length" and np.isfinite(da["bands"]) and np.isfinite(db["bands"])
                and da["bands"] != db["bands"]):
            reasons.append(f"bands {int(da['bands'])} at {_label(*a)}, {int(db['bands'])} at {_label(*b)}")
            bands_only = len(reasons) == 1
        if not reasons:
            continue
        if axis == "contrast":
            if math.log(b[1] / a[1]) < 2 * step_c * (1 - 1e-9):
                continue
            key = _cell_key(a[0], _geometric_midpoint(a[1], b[1]))
        else:
            if b[0] - a[0] < 2 * step_l * (1 - 1e-9):
                continue
            key = _cell_key(_length_midpoint(a[0], b[0]), EQUAL_FRICTION if bands_only else a[1])
        if key in planned:
            continue
        kind = "control" if math.isclose(key[1], EQUAL_FRICTION) else "boundary"
        group = [entry(key, seed, kind, "boundary: " + "; ".join(reasons)) for seed in s["start_seeds"]]
        planned[key] = set(s["start_seeds"])
        control = _cell_key(key[0], EQUAL_FRICTION)
        if control not in planned:
            group += [entry(control, seed, "control", f"control (contrast 1) of the new length "
                            f"{100 * key[0]:g} cm") for seed in s["start_seeds"]]
            planned[control] = set(s["start_seeds"])
        groups.append(group)
    # seeds where a call is undecided or band counts differ between seeds
    max_seeds, per_look = int(s["max_seeds"]), int(s["seeds_per_look"])
    for key, d in sorted(dec.items()):
        why = []
        if d["undecided"]:
            why.append("undecided: " + d["why"])
        if d["bands_differ"]:
            why.append(f"band counts differ between seeds ({int(d['bands_range'][0])}-{int(d['bands_range'][1])})")
        n_now = len(planned.get(key, ()))
        n_add = min(per_look, max_seeds - n_now)
        if not why or n_add <= 0:
            continue
        group = [entry(key, seed, "seeds", "; ".join(why)) for seed in new_seeds(key, n_add)]
        control = _cell_key(key[0], EQUAL_FRICTION)
        if d["undecided"] and control in dec and control != key:
            lack = min(len(planned[key]), max_seeds) - len(planned.get(control, ()))
            if lack > 0:
                group += [entry(control, seed, "control seeds", f"control of undecided cell {_label(*key)}")
                          for seed in new_seeds(control, lack)]
        groups.append(group)
    if not groups:
        return dict(base, runs=[], left_out=0, stop=dict(reason="decided", text=(
            f"stopped before round {k}: {STOP_REASONS['decided']}")))
    runs, left_out, total = [], 0, spent
    for group in groups:
        c = sum(cost(r["drum_length"], r["contrast"], r["seed"]) for r in group)
        if total + c <= budget * (1 + 1e-9):
            runs += group
            total += c
        else:
            left_out += len(group)
    if not runs:
        return dict(base, runs=[], left_out=left_out, stop=dict(reason="budget", text=(
            f"stopped before round {k}: {STOP_REASONS['budget']} (spent {spent:.4g} of {budget:g} {unit}; "
            f"{left_out} planned runs left out)")))
    return dict(base, runs=runs, left_out=left_out, stop=None)


# ---- tables of the rounds ----------------------------------------------------------------------
def rounds_table(plans: list[dict], cost_core_hours=None):
    """summary/rounds.csv: one row per run added (ROUNDS_COLUMNS), round by round."""
    import pandas as pd

    rows = []
    for plan in plans:
        for r in plan["runs"]:
            rows.append(dict(round=int(plan["round"]), **{k: r[k] for k in ROUNDS_COLUMNS[1:-1]},
                             estimated_core_hours=(cost_core_hours(r["drum_length"], r["contrast"], r["seed"])
                                                   if cost_core_hours else math.nan)))
    return pd.DataFrame(rows, columns=ROUNDS_COLUMNS)


def stop_text(plans: list[dict]) -> str:
    """Why the study stopped (the last plan's stop text), or that it has not."""
    stops = [p["stop"] for p in plans if p.get("stop")]
    return stops[-1]["text"] if stops else "not stopped yet: the next round is still to plan"


def rounds_markdown(plans: list[dict]) -> str:
    """The rounds section of summary.md: runs per round and kind, and why the study stopped."""
    lines = ["", "## Adaptive rounds", "", "| round | runs | why |", "| --- | --- | --- |"]
    for plan in plans:
        kinds: dict[str, int] = {}
        for r in plan["runs"]:
            kinds[r["kind"]] = kinds.get(r["kind"], 0) + 1
        if plan["runs"]:
            lines.append(f"| {plan['round']} | {len(plan['runs'])} | "
                         + ", ".join(f"{n} {kind}" for kind, n in kinds.items()) + " |")
    # the planner's calls (a cell's j-th look at call_level / 2^j) can differ from the table's
    # `called` above, which tests each cell once at call_level
    called = [_label(length, contrast) for length, contrast in (plans[-1].get("called") or [])] if plans else []
    lines += ["", "Called by the planner (the spending rule over looks; the table's `called` tests each cell "
              "once): " + (", ".join(called) or "none") + "."]
    lines += ["", f"Stop: {stop_text(plans)}.", ""]
    return "\n".join(lines)


# ---- the workflow's jobs (thin: files in, files out) --------------------------------------------
def run_cost(st):
    """cost(drum_length, contrast, seed) in the budget's unit of Study ``st``: 1 per run, or the
    run's estimated core-hours (bandsim.study.estimate_resources x threads)."""
    from .design import axes_run
    from .resources import estimate_resources

    unit, _ = budget_units(settings(st.spec))

    def core_hours(length, contrast, seed):
        run = axes_run(st.spec, {"drum_length": float(length), "contrast": float(contrast)}, int(seed))
        return estimate_resources(run.config, run.threads, st.resources)["seconds"] * run.threads / 3600.0

    if unit == "runs":
        return (lambda length, contrast, seed: 1.0), core_hours
    return core_hours, core_hours


def band_suffix(st) -> str:
    from .summary import BAND_CONVENTIONS

    return BAND_CONVENTIONS[st.band_convention][0]


def write_cell_table(metrics_paths, out_csv, st, run_files=None):
    """The cell table (``cell_table``) of the runs' metrics.json files, written atomically;
    ``run_files`` (the runs' cs.nc, in the order of ``metrics_paths``): the study-wide test."""
    import json

    from ..atomic import writing

    s = settings(st.spec)
    metrics = [json.loads(Path(p).read_text()) for p in metrics_paths]
    files = {m["run_id"]: f for m, f in zip(metrics, run_files)} if run_files else None
    table = cell_table(metrics, s["call_level"], band_suffix(st), files)
    with writing(out_csv) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    print(f"{len(table)} cells from {len(metrics_paths)} runs; {int(table['called'].sum())} with p_adjusted <= "
          f"{s['call_level']:g} (each look's own level: the round's plan)", flush=True)
    return table


def plan_line(plan: dict) -> str:
    """One line: round k adds N runs (by kind), or why the study stops."""
    if plan.get("stop"):
        return plan["stop"]["text"]
    kinds: dict[str, int] = {}
    for r in plan["runs"]:
        kinds[r["kind"]] = kinds.get(r["kind"], 0) + 1
    (unit, spent), = plan["spent"].items()
    extra = f"; {plan['left_out']} planned runs left out by the budget" if plan.get("left_out") else ""
    return (f"round {plan['round']}: {len(plan['runs'])} runs (" + ", ".join(f"{n} {k}" for k, n in kinds.items())
            + f"), spent so far {spent:.4g} of {plan['budget'][unit]:g} {unit}{extra}")


def plan_round_file(table_csv, round_paths, out_path, st, k: int) -> dict:
    """Round k's plan (``plan_round``) from the cell table after round k - 1 and the earlier round
    files; written to ``out_path`` (atomic) and said in one line on stdout."""
    import pandas as pd

    history = [start_round(st.spec) if _round_number(p) == 0 else read_round(p) for p in round_paths]
    cost, _ = run_cost(st)
    plan = plan_round(pd.read_csv(table_csv), history, settings(st.spec), cost, int(k))
    write_round(out_path, plan)
    print(plan_line(plan), flush=True)
    for r in plan["runs"]:
        print(f"  {r['run_id']}: {r['reason']}", flush=True)
    return plan


def write_rounds(round_paths, table_csv, out_csv, out_png, st):
    """summary/rounds.csv (``rounds_table``) and the rounds' phase diagram (``plot_rounds``)."""
    import pandas as pd

    from ..atomic import writing

    plans = [start_round(st.spec) if _round_number(p) == 0 else read_round(p) for p in round_paths]
    _, core_hours = run_cost(st)
    table = rounds_table(plans, core_hours)
    with writing(out_csv) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    cells = decision_table(pd.read_csv(table_csv), settings(st.spec), plans)
    with writing(out_png) as tmp:
        plot_rounds(cells, table, tmp, title=f"study {st.name}: {len(table)} runs in "
                    f"{table['round'].nunique()} rounds; {stop_text(plans)}")
    print(stop_text(plans), flush=True)
    return table


# ---- the boundaries and the irregular-grid diagram -------------------------------------------
def _called(table) -> list[bool]:
    """Per row: called (the planner's state where the table has it, else the column called)."""
    if "state" in table:
        return [s == "called" for s in table["state"]]
    return [bool(c) and not bool(ctl) for c, ctl in zip(table["called"], table["is_control"])]


def oscillation_boundary(table) -> dict[float, tuple[float, float]]:
    """length -> (highest called contrast, lowest uncalled contrast above it) of each length
    whose calls change from called to not called along contrast (the control counts as not
    called; an undecided cell as not called); the boundary lies between."""
    out = {}
    for length, cells in table.groupby("drum_length"):
        cells = cells.sort_values("contrast")
        calls = _called(cells)
        contrasts = cells["contrast"].to_list()
        for i in range(len(calls) - 1):
            if calls[i] and not calls[i + 1]:
                out[float(length)] = (float(contrasts[i]), float(contrasts[i + 1]))
    return out


def band_boundaries(table) -> list[tuple[float, float, float, int, int]]:
    """(contrast, length below, length above, bands below, bands above) of every pair of
    neighbouring lengths at one contrast whose band counts (modes) differ."""
    out = []
    for contrast, cells in table.groupby("contrast"):
        cells = cells.sort_values("drum_length")
        rows = list(cells.itertuples(index=False))
        for a, b in zip(rows, rows[1:]):
            if np.isfinite(a.n_bands_mode) and np.isfinite(b.n_bands_mode) and a.n_bands_mode != b.n_bands_mode:
                out.append((float(contrast), float(a.drum_length), float(b.drum_length), int(a.n_bands_mode),
                            int(b.n_bands_mode)))
    return out


def plot_rounds(table, rounds, path, title: str = "", reference=None) -> None:
    """Two panels over drum length (cm) x contrast (log): the oscillation calls (filled: called;
    open: not; grey square: control) with the boundary between called and uncalled cells, and
    the band counts with the boundaries between counts; each cell labelled with the round that
    added it (``rounds``: rounds_table). Cells sit where they were run: an irregular grid."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = {}
    for r in rounds.itertuples(index=False):
        key = _cell_key(r.drum_length, r.contrast)
        first[key] = min(first.get(key, r.round), r.round)
    fig, (ax_o, ax_b) = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    x = 100 * table["drum_length"].to_numpy(float)
    y = table["contrast"].to_numpy(float)
    for ax in (ax_o, ax_b):
        ax.set_yscale("log")
        ax.set_xlabel("drum length l (cm)")
        for xi, yi, key in zip(x, y, zip(table["drum_length"], table["contrast"])):
            k = first.get(_cell_key(*key))
            if k is not None:
                ax.annotate(str(k), (xi, yi), textcoords="offset points", xytext=(5, 4), fontsize=7)
    ax_o.set_ylabel("μ_SS/μ_LL")
    ctl = table["is_control"].to_numpy(bool)
    called = np.asarray(_called(table), bool)
    undecided = (table["state"] == "undecided").to_numpy(bool) if "state" in table else np.zeros(len(table), bool)
    ax_o.scatter(x[ctl], y[ctl], marker="s", c="0.6", s=30, label="control (contrast 1)")
    ax_o.scatter(x[~ctl & called], y[~ctl & called], marker="o", c="C3", s=36, label="oscillation called")
    ax_o.scatter(x[~ctl & ~called & ~undecided], y[~ctl & ~called & ~undecided], marker="o", facecolors="none",
                 edgecolors="C0", s=36, label="not called")
    if undecided.any():
        ax_o.scatter(x[undecided], y[undecided], marker="x", c="C1", s=36, label="undecided (at its last look)")
    bound = oscillation_boundary(table)
    if bound:
        ls = sorted(bound)
        ax_o.plot([100 * l for l in ls], [math.sqrt(bound[l][0] * bound[l][1]) for l in ls], "k--", lw=1,
                  label="boundary (geometric midpoint)")
    if reference:
        ls, cs = reference["c_star"]
        ax_o.plot(100 * np.asarray(ls), cs, color="0.5", lw=2, alpha=0.5, label="c*(l) of the map")
        for l_star in reference.get("l_star", []):
            ax_b.axvline(100 * l_star, color="0.5", lw=2, alpha=0.5)
    ax_o.set_title("oscillation calls (label: round added)", fontsize=9)
    ax_o.legend(fontsize=7, loc="best")
    sc = ax_b.scatter(x, y, c=table["n_bands_mode"].to_numpy(float), cmap="viridis", s=40)
    fig.colorbar(sc, ax=ax_b, label="bands (mode over seeds)")
    for contrast, l1, l2, _, _ in band_boundaries(table):
        xm = 50 * (l1 + l2)
        ax_b.plot([xm, xm], [contrast / 1.12, contrast * 1.12], "k-", lw=1.5)
    ax_b.set_title("band counts and the boundaries between counts (bars)"
                   + ("; grey: l* of the map" if reference else ""), fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def append_rounds_md(summary_md, round_paths) -> str:
    """Add ``rounds_markdown`` of the round files to summary.md (rewritten atomically)."""
    plans = [read_round(p) for p in round_paths]
    text = Path(summary_md).read_text() + rounds_markdown(plans)
    write_text(Path(summary_md), text)
    return text
