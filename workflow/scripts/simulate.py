"""Rule simulate: one run's config.yaml -> cs.nc (bandsim.study.run_simulation, i.e. `bandsim run`).

Exits with the engine's status (2 bad input, 3 unphysical, 4 no settle, 5 checkpoint, 75
interrupted after writing a checkpoint: a retry resumes from it)."""

import sys

from bandsim import study

with study.log_to(snakemake.log[0]):  # noqa: F821 (snakemake is injected by the script directive)
    status = study.run_simulation(
        snakemake.input.config,  # noqa: F821
        snakemake.output[0],  # noqa: F821
        threads=study.job_threads(snakemake.threads),  # noqa: F821
    )
sys.exit(status)
