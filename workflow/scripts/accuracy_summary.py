"""Rule accuracy_summary: speed_vs_error.csv and .png (bandsim.accuracy.summarize, plot)."""

import json
import os

import pandas as pd
import yaml

from bandsim import accuracy

acc = yaml.safe_load(open(os.environ.get("BANDSIM_ACCURACY_CONFIG", "config/accuracy.yaml")))
drum = pd.DataFrame([json.load(open(p)) for p in snakemake.input.drum])  # noqa: F821
contact = pd.read_csv(snakemake.input.contact)  # noqa: F821
summary = accuracy.summarize(drum, contact, reference=acc["reference"])
summary.to_csv(snakemake.output.csv, index=False)  # noqa: F821
accuracy.plot(summary, snakemake.output.png)  # noqa: F821
