# bandsim study: runs -> metrics -> tables and phase diagrams (docs/study.md).
#
#   snakemake --cores 2                                    # the default study (config/sweep.yaml)
#   snakemake --cores 2 --configfile config/smoke.yaml     # tiny runs, a few minutes
#   snakemake --cores 2 --configfile my.yaml               # my.yaml layered on config/sweep.yaml
#   snakemake -n --configfile config/paper.yaml            # the paper's runs A, B, C, with resources
#   snakemake --executor slurm --profile profiles/slurm    # on a SLURM cluster (set the partition)
#   snakemake --report results/report.html                 # HTML report with every figure
#
# Everything the rules do lives in bandsim.study; workflow/scripts/ only calls it. Parsing this
# file has no side effects (it reads, it never writes): a dry run, --report, --lint and every
# cluster job parse it.

import os
import re
from pathlib import Path

from snakemake.utils import min_version

import bandsim.study as study

min_version("8.20")

# The study: the configuration given with --configfile/--config, layered on its `base` (default
# config/sweep.yaml; `base: null` for none), checked against the study schema and then run by run
# by bandsim.params.RunConfig. A bad file stops here, before any job, with one line per problem.
STUDY = study.Study.from_config(config, root=workflow.basedir)
config.clear()
config.update(STUDY.config)  # the composed study: what the scripts read as snakemake.config
RUNS = STUDY.ids

# One Numba cache per study directory, compiled once by rule numba_cache before any simulation
# (jobs then only read it: no compile race). Respect a cache directory set by the user.
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path("results/.numba_cache").resolve()))
# netCDF/HDF5 on network file systems: file locking often fails there and is not needed here.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
# The cache marker is named by the engine's source digest: after an engine change it is simply
# missing; rule numba_cache makes it, and the simulations rerun with the new engine.
NUMBA_DONE = study.numba_marker()

wildcard_constraints:
    run="|".join(re.escape(r) for r in RUNS),

report: "workflow/report/workflow.rst"

SUMMARY = ["results/summary/runs.csv"]
if STUDY.phase_axes:
    SUMMARY += [f"results/summary/phase_{name}.{ext}" for name in ("oscillation", "bands") for ext in ("csv", "png")]
RUN_FILES = ["metrics.json", "delta_seg.csv", "spacetime.png", "binary.png", "delta_seg.png"]


rule all:
    default_target: True
    localrule: True
    input:
        SUMMARY,
        expand("results/runs/{run}/{name}", run=RUNS, name=RUN_FILES),


onstart:
    print(STUDY.describe(), flush=True)


include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyze.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/accuracy.smk"
