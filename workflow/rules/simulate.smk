# Per-run configuration and simulation.


rule numba_cache:
    # Compile every Numba kernel once (one SS impact + a 60-grain drum) into NUMBA_CACHE_DIR before
    # any simulation starts, so that parallel jobs never compile (and write) the cache at the same
    # time. Shared by every study (results/.numba_cache/). Its output is named by the engine's
    # digest, so an engine change makes it again, and with it every simulation (their input is
    # remade: results of two engines are never mixed). On SLURM it runs on a compute node (the
    # cache is specific to the CPU).
    output:
        NUMBA_DONE,
    log:
        NUMBA_DONE.removesuffix(".done") + ".log",
    threads: 1
    resources:
        runtime=20,
        mem_mb=2000,
    script:
        "../scripts/numba_cache.py"


rule run_config:
    # The run's complete RunConfig (engine defaults filled; the runtime keys threads, max_overlap
    # and checkpoint_every_rev left out) as YAML. The config is also the rule's param, so changing
    # any key that changes results reruns this rule (trigger "params") and, through the new
    # config.yaml (trigger "mtime"), the simulation and everything after it; adding a seed or an
    # axis value only adds runs; changing a runtime key or resources: reruns nothing.
    output:
        f"{R}/runs/{{run}}/config.yaml",
    params:
        config=lambda wc: STUDY.runs[wc.run].config,
    localrule: True
    script:
        "../scripts/run_config.py"


rule simulate:
    # One simulation: config.yaml -> cs.nc (docs/schema.md), written atomically (a failed run
    # leaves no cs.nc; a run the engine stopped leaves cs.partial.nc and its checkpoint, and its
    # log says how to go on). Threads from the run's threads (inside SLURM: SLURM_CPUS_PER_TASK);
    # the runtime keys (max_overlap, checkpoint_every_rev) are read from the study when the job
    # starts, so they are no rerun trigger. runtime (min) and mem_mb from grains x steps /
    # throughput (bandsim.study.estimate_resources), scaled by the attempt number on a retry.
    # priority: the rank of the run's expected wall time, so that the longest runs start first and
    # no long run is left to run alone at the end (a dry run lists them in that order).
    input:
        config=f"{R}/runs/{{run}}/config.yaml",
        # the synthetic engine (a stand-in of the workflow's tests) compiles nothing
        numba_cache=[] if "synthetic_engine" in config else ancient(NUMBA_DONE),
    output:
        f"{R}/runs/{{run}}/cs.nc",
    log:
        f"{R}/logs/simulate/{{run}}.log",
    benchmark:
        f"{R}/benchmarks/simulate/{{run}}.tsv"
    priority: lambda wc: STUDY.priority(wc.run)
    threads: lambda wc: STUDY.runs[wc.run].threads
    resources:
        runtime=lambda wc, attempt: STUDY.estimate(wc.run)["runtime_min"] * attempt,
        mem_mb=lambda wc, attempt: STUDY.estimate(wc.run)["mem_mb"] * attempt,
    script:
        "../scripts/simulate.py"
