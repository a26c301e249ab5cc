# Analysis and figures of one run (docs/analysis.md).


rule analyze_run:
    # metrics.json (bandsim.analysis + run id, swept values, wall time, throughput),
    # the Delta_seg(t) series and the paper's three per-run figures. config.yaml is an input too:
    # when a run's configuration changes and its new simulation fails, the old analysis is then
    # out of date (not silently kept and summarised), and the next invocation retries the run.
    input:
        nc="results/runs/{run}/cs.nc",
        config="results/runs/{run}/config.yaml",
    output:
        metrics="results/runs/{run}/metrics.json",
        series="results/runs/{run}/delta_seg.csv",
        spacetime=report(
            "results/runs/{run}/spacetime.png",
            caption="../report/spacetime.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "space-time c_s(z,t) (Fig. 3)"},
        ),
        binary=report(
            "results/runs/{run}/binary.png",
            caption="../report/binary.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "binary space-time (Fig. 1a)"},
        ),
        delta_seg=report(
            "results/runs/{run}/delta_seg.png",
            caption="../report/delta_seg.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "segregation function (Figs. 2, 4)"},
        ),
    params:
        swept=lambda wc: STUDY.runs[wc.run].swept(),
        # analysis window (first, last revolution) of the run, or None: a change reanalyses only
        window=lambda wc: STUDY.runs[wc.run].analysis_window,
    log:
        "results/logs/analyze_run/{run}.log",
    resources:
        runtime=15,
        mem_mb=2000,
    script:
        "../scripts/analyze_run.py"
