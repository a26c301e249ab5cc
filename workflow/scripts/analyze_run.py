"""Rule analyze_run: cs.nc -> metrics.json, delta_seg.csv and three figures (bandsim.study.analyze_run)."""

from bandsim import study

out = snakemake.output  # noqa: F821 (snakemake is injected by the script directive)
with study.log_to(snakemake.log[0]):  # noqa: F821
    study.analyze_run(
        snakemake.input.nc,  # noqa: F821
        metrics_path=out.metrics,
        series_path=out.series,
        spacetime_path=out.spacetime,
        binary_path=out.binary,
        delta_seg_path=out.delta_seg,
        run=snakemake.wildcards.run,  # noqa: F821
        axes=dict(snakemake.params.axes),  # noqa: F821
        window=snakemake.params.window,  # noqa: F821
    )
