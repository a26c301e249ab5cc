"""Rule round_summary: the runs' metrics after round k -> the cell table (bandsim.study.write_cell_table)."""

from bandsim import study

sm = snakemake  # noqa: F821 (injected by the script directive)
with study.log_to(sm.log[0]):
    study.write_cell_table(list(sm.input.metrics), sm.output[0], study.Study(sm.config),
                           list(sm.input.run_files) if hasattr(sm.input, "run_files") else None)
