"""Rule paper: the study's run files (and the kept ones) -> results/<study>/paper/ (bandsim.paper.make)."""

from bandsim import study
from bandsim.paper.make import make

with study.log_to(snakemake.log[0]):  # noqa: F821 (snakemake is injected by the script directive)
    make(snakemake.params.kind, snakemake.params.folders, snakemake.params.out)  # noqa: F821
