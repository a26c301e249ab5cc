# Per-run configuration and simulation.


rule numba_cache:
    # Compile every Numba kernel once (one SS impact + a 60-grain drum) into NUMBA_CACHE_DIR before
    # any simulation starts, so that parallel jobs never compile (and write) the cache at the same
    # time. Reruns when the engine's compiled source changes (params), without rerunning the
    # simulations (their input is ancient()). On SLURM it runs as a job, on a compute node.
    output:
        "results/.numba_cache.done",
    params:
        engine_digest=study.engine_source_digest(),
    log:
        "results/logs/numba_cache.log",
    threads: 1
    resources:
        runtime=20,
        mem_mb=2000,
    script:
        "../scripts/numba_cache.py"


rule run_config:
    # The run's complete RunConfig (engine defaults filled, threads left out) as YAML. The config
    # is also the rule's param, so changing any physics key in the sweep file reruns this rule
    # (rerun trigger "params"), and through the new config.yaml (trigger "mtime") the simulation
    # and everything after it; adding a seed or a length only adds runs. Changing run.threads or
    # resources: reruns nothing. (A script, not a run: block, which Snakemake would spawn as a
    # whole new Snakemake process per job.)
    output:
        "results/runs/{run}/config.yaml",
    params:
        config=lambda wc: STUDY.runs[wc.run].config,
    localrule: True
    script:
        "../scripts/run_config.py"


rule simulate:
    # One simulation: config.yaml -> cs.nc (docs/schema.md), written atomically (a failed run
    # leaves no file). Threads from the sweep's run.threads (inside SLURM: SLURM_CPUS_PER_TASK);
    # runtime (min) and mem_mb from grains x steps / throughput (bandsim.study.estimate_resources),
    # scaled by the attempt number when a job is retried (restart-times).
    input:
        config="results/runs/{run}/config.yaml",
        numba_cache=ancient("results/.numba_cache.done"),
    output:
        "results/runs/{run}/cs.nc",
    log:
        "results/logs/simulate/{run}.log",
    benchmark:
        "results/benchmarks/simulate/{run}.tsv"
    threads: STUDY.threads
    resources:
        runtime=lambda wc, attempt: STUDY.estimate(wc.run)["runtime_min"] * attempt,
        mem_mb=lambda wc, attempt: STUDY.estimate(wc.run)["mem_mb"] * attempt,
    script:
        "../scripts/simulate.py"
