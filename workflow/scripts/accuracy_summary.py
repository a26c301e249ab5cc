"""Rule accuracy_summary: speed_vs_error.csv and .png (bandsim.accuracy.summarize, plot)."""

import json

import pandas as pd

from bandsim import accuracy

acc = accuracy.load_config(snakemake.config["accuracy"])  # noqa: F821
drum = pd.DataFrame([json.load(open(p)) for p in snakemake.input.drum])  # noqa: F821
contact = pd.read_csv(snakemake.input.contact)  # noqa: F821
summary = accuracy.summarize(drum, contact, reference=acc["reference"])
summary.to_csv(snakemake.output.csv, index=False)  # noqa: F821
accuracy.plot(summary, snakemake.output.png)  # noqa: F821
