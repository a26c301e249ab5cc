# Speed against error (docs/accuracy.md): `snakemake --cores 2 accuracy`.
# Settings from config/accuracy.yaml, or the file given as `--config accuracy=PATH`. The file is
# read and checked (bandsim/schemas/accuracy.schema.yaml) only when an accuracy target is built:
# a broken accuracy file never stops the main study.

import functools

import bandsim.accuracy as accuracy


@functools.cache
def accuracy_settings():
    return accuracy.load_config(config["accuracy"])


rule accuracy:
    localrule: True
    input:
        "results/accuracy/speed_vs_error.csv",
        "results/accuracy/speed_vs_error.png",


rule accuracy_contact:
    # Contact-level errors of every setting (bandsim collide against the analytical law).
    input:
        numba_cache=ancient(NUMBA_DONE),
    output:
        "results/accuracy/contact.csv",
    log:
        "results/logs/accuracy/contact.log",
    threads: 1
    script:
        "../scripts/accuracy_contact.py"


rule accuracy_drum:
    # One short drum run of one setting and seed: cost and drum-level metrics (or "unstable").
    input:
        numba_cache=ancient(NUMBA_DONE),
    output:
        "results/accuracy/drum/{setting}_s{seed}.json",
    log:
        "results/logs/accuracy/{setting}_s{seed}.log",
    wildcard_constraints:
        setting=accuracy.SETTING_PATTERN,
        seed=r"\d+",
    threads: 1
    script:
        "../scripts/accuracy_drum.py"


rule accuracy_summary:
    # Means over seeds with 95 % intervals, differences from the reference, and the figure.
    input:
        contact="results/accuracy/contact.csv",
        drum=lambda wc: expand("results/accuracy/drum/{setting}_s{seed}.json",
                               setting=[s.name for s in accuracy.settings_from_config(accuracy_settings())],
                               seed=accuracy_settings()["seeds"]),
    output:
        csv="results/accuracy/speed_vs_error.csv",
        png=report("results/accuracy/speed_vs_error.png", caption="../report/speed_vs_error.rst",
                   category="Accuracy"),
    localrule: True
    script:
        "../scripts/accuracy_summary.py"
