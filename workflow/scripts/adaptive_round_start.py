"""Rule round_start: an adaptive study's round 0, the starting grid (bandsim.study.write_round)."""

from bandsim import study

study.write_round(snakemake.output[0], snakemake.params.plan)  # noqa: F821 (injected by the script directive)
