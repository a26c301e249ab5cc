"""Rule accuracy_drum: one drum run of one setting and seed (bandsim.accuracy.drum_run)."""

import sys

from bandsim import accuracy

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821
acc = accuracy.load_config(snakemake.config["accuracy"])  # noqa: F821
setting = accuracy.setting_by_name(acc, snakemake.wildcards.setting)  # noqa: F821
row = accuracy.drum_run(setting, int(snakemake.wildcards.seed), acc["base"])  # noqa: F821
accuracy.write_json(row, snakemake.output[0])  # noqa: F821
