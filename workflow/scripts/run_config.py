"""Rule run_config: write one run's complete config.yaml (bandsim.study.write_run_config)."""

from bandsim import study

study.write_run_config(dict(snakemake.params.config), snakemake.output[0])  # noqa: F821 (injected)
