# bandsim parameter study: drum lengths x friction contrasts x seeds -> runs -> metrics -> phase diagrams.
#
#   snakemake --cores 2                                   # the default study (config/sweep.yaml)
#   snakemake --cores 2 --configfile config/smoke.yaml    # tiny runs, a few minutes
#   snakemake --executor slurm --profile profiles/slurm   # on a SLURM cluster (set the partition)
#   snakemake --report results/report.html                # HTML report with every figure
#
# Everything the rules do lives in bandsim.study (docs/study.md); workflow/scripts/ only calls it.

import json
import os
from pathlib import Path

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

import bandsim.study as study

min_version("8.20")

# The default study. A --configfile given on the command line replaces it (it is not merged into
# it: a smoke or custom sweep file must be complete on its own).
if not workflow.overwrite_configfiles:
    configfile: "config/sweep.yaml"

# Bad sweep files stop here, before any job: first the JSON schema (unknown key, wrong type,
# empty or duplicated list, out-of-range length or contrast), then every run through
# bandsim.params.RunConfig (engine limits, e.g. a drum too narrow for the grains).
SCHEMA = "workflow/schemas/sweep.schema.yaml"
try:
    validate(config, SCHEMA)
except WorkflowError:
    # Say it in one line per problem, each naming its key (snakemake's message dumps the schema).
    study.validate_sweep(config, Path(workflow.basedir) / SCHEMA)
    raise
STUDY = study.Study(config)
RUNS = STUDY.ids

# One Numba cache per study directory, compiled once by rule numba_cache before any simulation
# (jobs then only read it: no compile race). Respect a cache directory set by the user.
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path("results/.numba_cache").resolve()))
# netCDF/HDF5 on network file systems: file locking often fails there and is not needed here.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

# An engine change makes the compiled cache stale. Snakemake (9.27) schedules only the cache job
# when a params change is what triggers it and the simulations take it as ancient() input, so a
# stale marker is removed here instead: the cache job then runs as if new, and the rest of the DAG
# (missing outputs) is scheduled in the same invocation.
_NUMBA_DONE = Path("results/.numba_cache.done")
if _NUMBA_DONE.exists():
    try:
        _recorded = json.loads(_NUMBA_DONE.read_text()).get("engine_digest")
    except ValueError:
        _recorded = None
    if _recorded != study.engine_source_digest():
        _NUMBA_DONE.unlink()

wildcard_constraints:
    run=r"L[0-9.]+cm_c[0-9.]+_s[0-9]+",

report: "workflow/report/workflow.rst"

SUMMARY = [
    "results/summary/runs.csv",
    "results/summary/phase_oscillation.csv",
    "results/summary/phase_oscillation.png",
    "results/summary/phase_bands.csv",
    "results/summary/phase_bands.png",
]
RUN_FILES = ["metrics.json", "delta_seg.csv", "spacetime.png", "binary.png", "delta_seg.png"]


rule all:
    default_target: True
    localrule: True
    input:
        SUMMARY,
        expand("results/runs/{run}/{name}", run=RUNS, name=RUN_FILES),


onstart:
    cost = STUDY.total_cost()
    print(f"bandsim study: {cost['runs']} runs, {cost['particle_steps']:.3g} particle-steps, "
          f"about {cost['core_seconds'] / 3600:.2f} core-hours at "
          f"{STUDY.resources['throughput_per_thread']:.3g} particle-steps/s per thread", flush=True)


include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyze.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/accuracy.smk"
