"""Rule drum_view: cs.nc -> drum_3d.png, the drum at the last snapshot (bandsim.study.drum_view)."""

from bandsim import study

with study.log_to(snakemake.log[0]):  # noqa: F821 (snakemake is injected by the script directive)
    study.drum_view(snakemake.input.nc, snakemake.output.view, run=snakemake.wildcards.run)  # noqa: F821
