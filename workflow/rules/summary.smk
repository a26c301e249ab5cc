# Study-wide tables and phase diagrams (cheap: run on the submitting machine).


rule summarize:
    # One row per run: swept values, seed, grains, revolutions, every metric, wall time, throughput,
    # engine digest (the log warns when runs of different engines are mixed).
    input:
        expand("results/runs/{run}/metrics.json", run=RUNS),
    output:
        report("results/summary/runs.csv", caption="../report/runs.rst", category="Summary"),
    log:
        "results/logs/summarize.log",
    localrule: True
    script:
        "../scripts/summarize.py"


rule phase_diagrams:
    # Over the study's two phase axes (drum length x contrast for a product study; phase_axes of a
    # sweep): fraction of seeds oscillating + median period; band counts; end-cap layer species.
    # Not for named runs.
    input:
        "results/summary/runs.csv",
    params:
        axes=list(STUDY.phase_axes or ("drum_length", "contrast")),
    output:
        oscillation_csv=report("results/summary/phase_oscillation.csv",
                               caption="../report/phase_oscillation_table.rst", category="Summary"),
        oscillation_png=report("results/summary/phase_oscillation.png",
                               caption="../report/phase_oscillation.rst", category="Summary"),
        bands_csv=report("results/summary/phase_bands.csv",
                         caption="../report/phase_bands_table.rst", category="Summary"),
        bands_png=report("results/summary/phase_bands.png",
                         caption="../report/phase_bands.rst", category="Summary"),
        cap_layer_csv=report("results/summary/phase_cap_layer.csv",
                             caption="../report/phase_cap_layer_table.rst", category="Summary"),
        cap_layer_png=report("results/summary/phase_cap_layer.png",
                             caption="../report/phase_cap_layer.rst", category="Summary"),
    log:
        "results/logs/phase_diagrams.log",
    localrule: True
    script:
        "../scripts/phase_diagrams.py"
