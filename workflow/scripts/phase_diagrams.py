"""Rule phase_diagrams: runs.csv -> phase tables and heat maps (bandsim.study.write_phase_diagrams)."""

from bandsim import study

out = snakemake.output  # noqa: F821 (snakemake is injected by the script directive)
p = snakemake.params  # noqa: F821
with study.log_to(snakemake.log[0]):  # noqa: F821
    study.write_phase_diagrams(
        snakemake.input.runs,  # noqa: F821
        oscillation_csv=out.oscillation_csv,
        oscillation_png=out.oscillation_png,
        bands_csv=out.bands_csv,
        bands_png=out.bands_png,
        cap_layer_csv=out.cap_layer_csv,
        cap_layer_png=out.cap_layer_png,
        axes=tuple(p.axes),
        measure=p.measure,
        band_convention=p.band_convention,
        controls=dict(p.controls),
        run_files=dict(p.run_files),
    )
