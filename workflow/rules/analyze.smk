# Analysis and figures of one run (docs/analysis.md).


rule analyze_run:
    # metrics.json (bandsim.analysis + run id, axes, wall time, throughput), the Delta_seg(t)
    # series and the paper's three per-run figures. The window of the time-resolved tests is the
    # configured one (analysis.window, a named run's analysis_window), else the run's own before
    # its bands merge. config.yaml is an input too: when a run's configuration changes and its new
    # simulation fails, the old analysis is then out of date (not silently kept and summarised),
    # and the next invocation retries the run. Priority above every simulation's: a run is
    # analysed as soon as it is simulated.
    input:
        nc=f"{R}/runs/{{run}}/cs.nc",
        config=f"{R}/runs/{{run}}/config.yaml",
    output:
        metrics=f"{R}/runs/{{run}}/metrics.json",
        series=f"{R}/runs/{{run}}/delta_seg.csv",
        spacetime=report(
            f"{R}/runs/{{run}}/spacetime.png",
            caption="../report/spacetime.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "space-time c_s(z,t) (Fig. 3)"},
        ),
        binary=report(
            f"{R}/runs/{{run}}/binary.png",
            caption="../report/binary.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "binary space-time (Fig. 1a)"},
        ),
        delta_seg=report(
            f"{R}/runs/{{run}}/delta_seg.png",
            caption="../report/delta_seg.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "segregation function (Figs. 2, 4)"},
        ),
    params:
        axes=lambda wc: STUDY.runs[wc.run].axes,
        # analysis window (first, last revolution) of the run, or None: a change reanalyses only
        window=lambda wc: STUDY.runs[wc.run].analysis_window,
    log:
        f"{R}/logs/analyze_run/{{run}}.log",
    priority: STUDY.analysis_priority
    resources:
        runtime=20,
        mem_mb=2000,
    script:
        "../scripts/analyze_run.py"


rule drum_view:
    # The drum at the run's last particle snapshot, grains as spheres coloured by species, along
    # the axis and from the side (paper Fig. 1b): OVITO's software ray tracer where it can render
    # (no GPU, no display), else matplotlib; the log says which and how long. Only runs that record
    # snapshots (snapshot_revolutions) ask for it (Snakefile: DRUM_VIEWS).
    input:
        nc=f"{R}/runs/{{run}}/cs.nc",
    output:
        view=report(
            f"{R}/runs/{{run}}/drum_3d.png",
            caption="../report/drum_3d.rst",
            category="Runs",
            subcategory="{run}",
            labels={"run": "{run}", "figure": "3-D view of the drum (Fig. 1b)"},
        ),
    log:
        f"{R}/logs/drum_view/{{run}}.log",
    priority: STUDY.analysis_priority
    resources:
        runtime=10,
        mem_mb=2000,
    script:
        "../scripts/drum_view.py"
