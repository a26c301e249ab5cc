# Study-wide tables, phase diagrams and summary.md (cheap: run on the submitting machine).

MEASURE = STUDY.oscillation_measure
SUMMARY_PARAMS = dict(
    measure=MEASURE,
    band_convention=STUDY.band_convention,
    # run id -> its equal-friction control's run ids; run id -> its cs.nc (an adaptive study's
    # runs are known once its rounds are planned: functions, evaluated when the job is made)
    controls=lambda wc: STUDY.controls(),
    run_files=lambda wc: {r: f"{R}/runs/{r}/cs.nc" for r in STUDY.ids},
)


rule summarize:
    # One row per run: axis values, seed, grains, revolutions, every metric, wall time, throughput,
    # engine digest (the log warns when runs of different engines are mixed).
    input:
        run_files("metrics.json"),
    output:
        report(f"{R}/summary/runs.csv", caption="../report/runs.rst", category="Summary"),
    log:
        f"{R}/logs/summarize.log",
    localrule: True
    script:
        "../scripts/summarize.py"


rule summary_md:
    # The table a user reads first: one row per cell (the runs that differ only in their seed)
    # with each seed's bands, the oscillation measure over its threshold and the cap layers.
    input:
        runs=f"{R}/summary/runs.csv",
        run_files=run_files_if(MEASURE.startswith("comparative")),
    params:
        name=STUDY.name,
        cell_axes=[a for a, _ in STUDY.axes] or ["run"],
        # an adaptive study's rounds and why it stopped, below the table
        rounds=lambda wc: [str(p) for p in study.round_files(R)] if ADAPTIVE else [],
        **SUMMARY_PARAMS,
    output:
        report(f"{R}/summary/summary.md", caption="../report/summary_md.rst", category="Summary"),
    log:
        f"{R}/logs/summary_md.log",
    localrule: True
    script:
        "../scripts/summary_md.py"


rule phase_diagrams:
    # Over the study's two phase axes (drum length x contrast for a product study; phase_axes of a
    # grid): the oscillation measure over its threshold; each seed's band counts; end-cap layer
    # species. Not for named runs.
    input:
        runs=f"{R}/summary/runs.csv",
        run_files=run_files_if(MEASURE.startswith("comparative")),
    params:
        axes=list(STUDY.phase_axes or ("drum_length", "contrast")),
        **SUMMARY_PARAMS,
    output:
        oscillation_csv=report(f"{R}/summary/phase_oscillation.csv",
                               caption="../report/phase_oscillation_table.rst", category="Summary"),
        oscillation_png=report(f"{R}/summary/phase_oscillation.png",
                               caption="../report/phase_oscillation.rst", category="Summary"),
        bands_csv=report(f"{R}/summary/phase_bands.csv",
                         caption="../report/phase_bands_table.rst", category="Summary"),
        bands_png=report(f"{R}/summary/phase_bands.png",
                         caption="../report/phase_bands.rst", category="Summary"),
        cap_layer_csv=report(f"{R}/summary/phase_cap_layer.csv",
                             caption="../report/phase_cap_layer_table.rst", category="Summary"),
        cap_layer_png=report(f"{R}/summary/phase_cap_layer.png",
                             caption="../report/phase_cap_layer.rst", category="Summary"),
    log:
        f"{R}/logs/phase_diagrams.log",
    localrule: True
    script:
        "../scripts/phase_diagrams.py"
