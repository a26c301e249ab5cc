"""Rule numba_cache: compile bandsim's Numba kernels once (bandsim.study.warm_numba_cache)."""

from bandsim import study

with study.log_to(snakemake.log[0]):  # noqa: F821 (snakemake is injected by the script directive)
    print(study.warm_numba_cache(snakemake.output[0]))  # noqa: F821
