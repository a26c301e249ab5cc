"""Rule summary_md: runs.csv -> summary.md, one row per cell (bandsim.study.write_summary_md)."""

from bandsim import study

p = snakemake.params  # noqa: F821 (snakemake is injected by the script directive)
with study.log_to(snakemake.log[0]):  # noqa: F821
    study.write_summary_md(snakemake.input.runs, snakemake.output[0], p.cell_axes, p.name,  # noqa: F821
                           measure=p.measure, band_convention=p.band_convention, controls=dict(p.controls),
                           run_files=dict(p.run_files))
    if p.rounds:  # an adaptive study: its rounds and why it stopped, below the table
        study.append_rounds_md(snakemake.output[0], list(p.rounds))  # noqa: F821
