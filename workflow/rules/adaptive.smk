# Adaptive studies (design: adaptive; docs/study.md, "Adaptive studies"): a data-dependent DAG.
# Round 0 is the starting grid (known when the Snakefile is parsed, so a dry run lists its runs
# and their cost). Round k >= 1 is planned by checkpoint plan_round from the cell table after
# round k - 1 (rule round_summary); the plan, results/<study>/rounds/round_<k>.yaml, names the
# runs it adds (or why the study stops), and Snakemake re-evaluates the DAG once it exists. The
# target walks the plans until one says stop, so one invocation runs every round; a finished
# round, run or plan is never made again, so an interrupted study resumes where it stopped.
# Nothing here applies to the other designs.

ROUNDS = f"{R}/rounds"


def round_plan_file(k):
    """Round k's plan: round 0 from the study file, later ones from checkpoint plan_round (waits for it)."""
    return f"{ROUNDS}/round_0.yaml" if int(k) == 0 else checkpoints.plan_round.get(k=int(k)).output[0]


def adaptive_plans():
    """Every round's plan, round 0 first, up to the one that says stop."""
    plans, k = [], 0
    while True:
        plan = study.start_round(STUDY.spec) if k == 0 else study.read_round(round_plan_file(k))
        plans.append(plan)
        if plan.get("stop") or k > int(STUDY.spec["adaptive"]["max_rounds"]):
            return plans
        k += 1


def adaptive_run_ids():
    """The ids of every run of every round (the study's whole run list once it has stopped)."""
    return list(dict.fromkeys(r["run_id"] for plan in adaptive_plans() for r in plan["runs"]))


def round_inputs(wildcards):
    """The plans of rounds 0..k and the metrics of their runs."""
    k = int(wildcards.k)
    files = [round_plan_file(j) for j in range(k + 1)]
    ids = [r["run_id"] for j, f in enumerate(files)
           for r in (study.start_round(STUDY.spec) if j == 0 else study.read_round(f))["runs"]]
    ids = list(dict.fromkeys(ids))
    out = dict(rounds=files, metrics=expand(f"{R}/runs/{{run}}/metrics.json", run=ids))
    if STUDY.oscillation_measure == "comparative":  # the summary's study-wide test reads the run files
        out["run_files"] = expand(f"{R}/runs/{{run}}/cs.nc", run=ids)
    return out


if ADAPTIVE:

    rule round_start:
        # Round 0: the starting grid drum_lengths x contrasts x seeds, each run with its reason.
        output:
            f"{ROUNDS}/round_0.yaml",
        params:
            plan=lambda wc: study.start_round(STUDY.spec),
        localrule: True
        script:
            "../scripts/adaptive_round_start.py"

    rule round_summary:
        # The cell table after round k: each cell's oscillation call against its control (ratio,
        # interval, p, study-wide corrected p, called: the summary's comparative test when the
        # study's oscillation_measure is comparative) and its seeds' band counts.
        input:
            unpack(round_inputs),
        output:
            f"{ROUNDS}/summary_{{k}}.csv",
        log:
            f"{R}/logs/round_summary_{{k}}.log",
        wildcard_constraints:
            k=r"\d+",
        localrule: True
        script:
            "../scripts/adaptive_round_summary.py"

    checkpoint plan_round:
        # Round k's plan from the cell table after round k - 1 and the earlier plans
        # (bandsim.study.plan_round): the runs it adds with a reason each, or why the study stops
        # (said in this log, on the terminal and in summary.md). Edit it before the round runs.
        input:
            table=lambda wc: f"{ROUNDS}/summary_{int(wc.k) - 1}.csv",
            rounds=lambda wc: [round_plan_file(j) for j in range(int(wc.k))],
        output:
            f"{ROUNDS}/round_{{k}}.yaml",
        log:
            f"{R}/logs/plan_round_{{k}}.log",
        wildcard_constraints:
            k=r"[1-9]\d*",
        localrule: True
        script:
            "../scripts/adaptive_plan_round.py"

    rule rounds_table:
        # One row per run added: its round, kind and reason; and the phase diagram of the rounds.
        input:
            rounds=lambda wc: [round_plan_file(p["round"]) for p in adaptive_plans()],
            table=lambda wc: f"{ROUNDS}/summary_{max(p['round'] for p in adaptive_plans() if p['runs'])}.csv",
        output:
            csv=report(f"{R}/summary/rounds.csv", caption="../report/rounds.rst", category="Summary"),
            png=report(f"{R}/summary/phase_rounds.png", caption="../report/phase_rounds.rst", category="Summary"),
        log:
            f"{R}/logs/rounds_table.log",
        localrule: True
        script:
            "../scripts/adaptive_rounds_table.py"
