"""Rule accuracy_contact: contact-level errors of every setting (bandsim.accuracy)."""

import os
import sys

import pandas as pd
import yaml

from bandsim import accuracy

sys.stderr = open(snakemake.log[0], "w")  # noqa: F821
acc = yaml.safe_load(open(os.environ.get("BANDSIM_ACCURACY_CONFIG", "config/accuracy.yaml")))
rows = [accuracy.contact_errors(s) for s in accuracy.settings_from_config(acc)]
pd.DataFrame(rows).to_csv(snakemake.output[0], index=False)  # noqa: F821
