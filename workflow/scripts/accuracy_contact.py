"""Rule accuracy_contact: contact-level errors of every setting (bandsim.accuracy)."""

import sys

import pandas as pd

from bandsim import accuracy

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821
acc = accuracy.load_config(snakemake.config["accuracy"])  # noqa: F821
rows = [accuracy.contact_errors(s) for s in accuracy.settings_from_config(acc)]
pd.DataFrame(rows).to_csv(snakemake.output[0], index=False)  # noqa: F821
