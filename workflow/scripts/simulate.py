"""Rule simulate: one run's config.yaml -> cs.nc (bandsim.study.run_simulation).

Exits with the engine's status (2 bad input, 3 stopped by the engine: samples in cs.partial.nc,
4 no settle, 5 checkpoint, 75 interrupted after writing a checkpoint: a retry resumes from it)."""

import sys

from bandsim import study

sm = snakemake  # noqa: F821 (injected by the script directive)
run = study.Study(sm.config).runs[sm.wildcards.run]  # the composed study: runtime keys are read here
with study.log_to(sm.log[0]):
    status = study.run_simulation(sm.input.config, sm.output[0], threads=study.job_threads(sm.threads),
                                  runtime=run.runtime)
sys.exit(status)
