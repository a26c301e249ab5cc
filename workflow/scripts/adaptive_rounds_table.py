"""Rule rounds_table: every round's plan -> summary/rounds.csv and the rounds' phase diagram."""

from bandsim import study

sm = snakemake  # noqa: F821 (injected by the script directive)
with study.log_to(sm.log[0]):
    study.write_rounds(list(sm.input.rounds), sm.input.table, sm.output.csv, sm.output.png, study.Study(sm.config))
