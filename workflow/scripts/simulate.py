"""Rule simulate: one run's config.yaml -> cs.nc (bandsim.study.run_simulation), then one line on
the terminal: how many of the study's simulations are done and the time left.

Exits with the engine's status (2 bad input, 3 stopped by the engine: samples in cs.partial.nc,
4 no settle, 5 checkpoint, 75 interrupted after writing a checkpoint: a retry resumes from it)."""

import os
import sys

from bandsim import study

sm = snakemake  # noqa: F821 (injected by the script directive)
st = study.Study(sm.config)  # the composed study: runtime keys are read here
run = st.runs[sm.wildcards.run]
with study.log_to(sm.log[0]):
    if "synthetic_engine" in sm.config:  # the stand-in of the workflow's tests: a known phase map
        status = study.run_synthetic(sm.input.config, sm.output[0], sm.config["synthetic_engine"])
    else:
        status = study.run_simulation(sm.input.config, sm.output[0], threads=study.job_threads(sm.threads),
                                      runtime=run.runtime)
# after the job, so that it counts itself (Snakemake prints the job count; this adds the time left)
print(study.progress_line(st, ".", int(os.environ.get("BANDSIM_STUDY_CORES", "1"))), file=sys.stderr, flush=True)
sys.exit(status)
