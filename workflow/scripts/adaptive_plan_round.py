"""Checkpoint plan_round: the cell table after round k - 1 -> round k's plan (bandsim.study.plan_round_file)."""

import sys

from bandsim import study

sm = snakemake  # noqa: F821 (injected by the script directive)
with study.log_to(sm.log[0]):
    plan = study.plan_round_file(sm.input.table, list(sm.input.rounds), sm.output[0], study.Study(sm.config),
                                 int(sm.wildcards.k))
print(f"bandsim adaptive: {study.plan_line(plan)}", file=sys.stderr, flush=True)
