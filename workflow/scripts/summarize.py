"""Rule summarize: every run's metrics.json -> results/<study>/summary/runs.csv (bandsim.study.write_runs_csv)."""

from bandsim import study

with study.log_to(snakemake.log[0]):  # noqa: F821 (snakemake is injected by the script directive)
    study.write_runs_csv(list(snakemake.input), snakemake.output[0])  # noqa: F821
