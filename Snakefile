# bandsim study: runs -> metrics -> tables, phase diagrams and summary.md in results/<study>/ (docs/study.md).
#
#   make study                                             # the default study and its report (results/default/)
#   snakemake --cores 2                                    # the default study (config/sweep.yaml, name: default)
#   snakemake --cores 2 --configfile config/smoke.yaml     # tiny runs, a few minutes (results/smoke/)
#   snakemake --cores 2 --configfile my.yaml               # my.yaml layered on config/sweep.yaml (results/my/)
#   snakemake -n --configfile config/paper.yaml            # the paper's runs A, B, C, with resources
#   snakemake --cores 2 --configfile config/reproduce.yaml # runs B and C, ending with results/reproduce/paper/
#   snakemake --executor slurm --profile profiles/slurm    # on a SLURM cluster (set the partition)
#   snakemake --report results/default/report.html         # HTML report with every figure and caption
#
# Everything the rules do lives in bandsim.study; workflow/scripts/ only calls it. Parsing this
# file has no side effects (it reads, it never writes): a dry run, --report, --lint and every
# cluster job parse it.

import os
import re
from pathlib import Path

from snakemake.utils import min_version

import bandsim.study as study

min_version("9.17")  # priority given per job by a function (the simulations' longest-first order)

# The study: the configuration given with --configfile/--config, layered on its `base` (default
# config/sweep.yaml; `base: null` for none), named (its `name:`, else the --configfile's stem),
# checked against the study schema and then run by run by bandsim.params.RunConfig. A bad file
# stops here, before any job, with one line per problem.
STUDY = study.Study.from_config(config, root=workflow.basedir, configfiles=workflow.overwrite_configfiles)
config.clear()
config.update(STUDY.config)  # the composed study: what the scripts read as snakemake.config
RUNS = STUDY.ids
R = STUDY.results  # results/<study name>: everything of this study, and nothing of another
CORES = int(workflow.resource_settings.cores or workflow.resource_settings.nodes or 1)

# One Numba cache for every study, compiled once by rule numba_cache before any simulation (jobs
# then only read it: no compile race). Respect a cache directory set by the user.
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path("results/.numba_cache").resolve()))
# netCDF/HDF5 on network file systems: file locking often fails there and is not needed here.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
# what each finished simulation's progress line assumes (bandsim.study.progress_line)
os.environ["BANDSIM_STUDY_CORES"] = str(CORES)
# The cache marker is named by the engine's source digest: after an engine change it is simply
# missing; rule numba_cache makes it, and the simulations rerun with the new engine.
NUMBA_DONE = study.numba_marker()

# An adaptive study's runs are planned round by round (workflow/rules/adaptive.smk): their ids
# follow the product's pattern, and the list grows as each round's plan appears.
ADAPTIVE = STUDY.design == "adaptive"

wildcard_constraints:
    run=r"L[0-9.]+cm_c[0-9.]+_s[0-9]+" if ADAPTIVE else "|".join(re.escape(r) for r in RUNS),

report: "workflow/report/workflow.rst"

SUMMARY = [f"{R}/summary/runs.csv", f"{R}/summary/summary.md"]
if STUDY.phase_axes:
    SUMMARY += [f"{R}/summary/phase_{name}.{ext}" for name in ("oscillation", "bands", "cap_layer")
                for ext in ("csv", "png")]
RUN_FILES = ["metrics.json", "delta_seg.csv", "spacetime.png", "binary.png", "delta_seg.png"]
# the 3-D view of the drum, for each run that records particle snapshots (snapshot_revolutions)
DRUM_VIEWS = [f"{R}/runs/{rid}/drum_3d.png" for rid in RUNS if study.has_snapshots(STUDY.runs[rid].config)]


def run_files_if(measure_needs_them):
    """The runs' cs.nc, as input of a summary rule when its oscillation measure reads them."""
    return run_files("cs.nc") if measure_needs_them else []


def run_files(name):
    """Input function: ``name`` (metrics.json, cs.nc, ...) of every run of the study; an adaptive
    study's once its last round is planned (adaptive_run_ids waits for each round's plan)."""
    return lambda wc: expand(f"{R}/runs/{{run}}/{name}", run=adaptive_run_ids() if ADAPTIVE else RUNS)


rule all:
    default_target: True
    localrule: True
    input:
        SUMMARY,
        [run_files(name) for name in RUN_FILES],
        STUDY.paper_files(),
        DRUM_VIEWS,
        [f"{R}/summary/rounds.csv", f"{R}/summary/phase_rounds.png"] if ADAPTIVE else [],


# The study line (name, folder, size, expected cost), in the main process only (not in each
# cluster job): a dry run prints it too.
if workflow.is_main_process:
    print(STUDY.describe(CORES), flush=True)


onstart:
    print(study.progress_line(STUDY, workflow.basedir, CORES), flush=True)


include: "workflow/rules/adaptive.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyze.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/accuracy.smk"
include: "workflow/rules/paper.smk"
