# Speed against error (docs/accuracy.md): `snakemake --cores 2 accuracy`.
# Settings from config/accuracy.yaml, or the file given as `--config accuracy=PATH`. The file is
# read and checked (bandsim/schemas/accuracy.schema.yaml) only when an accuracy target is built:
# a broken accuracy file never stops the main study.

import functools

from snakemake.exceptions import WorkflowError

import bandsim.accuracy as accuracy


@functools.cache
def accuracy_settings():
    return accuracy.load_config(config["accuracy"])


def accuracy_dir(wildcards=None):
    """results/accuracy/<name>/ of the settings file in use (name: the file's `name`)."""
    return f"results/accuracy/{accuracy_settings()['name']}"


def check_accuracy_name(wildcards):
    """A study folder is built only from the settings file that names it."""
    name = accuracy_settings()["name"]
    if wildcards.acc != name:
        raise WorkflowError(f"results/accuracy/{wildcards.acc}/ comes from another settings file: the one in "
                            f"use names its study {name!r}; pass --config accuracy=PATH of the file named "
                            f"{wildcards.acc!r}")
    return []


rule accuracy:
    localrule: True
    input:
        lambda wc: accuracy_dir() + "/speed_vs_error.csv",
        lambda wc: accuracy_dir() + "/speed_vs_error.png",


rule accuracy_contact:
    # Contact-level errors of every setting (bandsim collide against the analytical law).
    input:
        numba_cache=ancient(NUMBA_DONE),
        name=check_accuracy_name,
    output:
        "results/accuracy/{acc}/contact.csv",
    log:
        "results/accuracy/{acc}/logs/contact.log",
    threads: 1
    script:
        "../scripts/accuracy_contact.py"


rule accuracy_drum:
    # One short drum run of one setting and seed: cost and drum-level metrics (or "unstable").
    input:
        numba_cache=ancient(NUMBA_DONE),
        name=check_accuracy_name,
    output:
        "results/accuracy/{acc}/drum/{setting}_s{seed}.json",
    log:
        "results/accuracy/{acc}/logs/{setting}_s{seed}.log",
    wildcard_constraints:
        acc=r"[A-Za-z0-9_-]+",
        setting=accuracy.SETTING_PATTERN,
        seed=r"\d+",
    threads: 1
    script:
        "../scripts/accuracy_drum.py"


rule accuracy_summary:
    # Means over seeds with 95 % intervals, differences from the reference, and the figure.
    input:
        contact="results/accuracy/{acc}/contact.csv",
        drum=lambda wc: expand("results/accuracy/{acc}/drum/{setting}_s{seed}.json", acc=wc.acc,
                               setting=[s.name for s in accuracy.settings_from_config(accuracy_settings())],
                               seed=accuracy_settings()["seeds"]),
    output:
        csv="results/accuracy/{acc}/speed_vs_error.csv",
        png=report("results/accuracy/{acc}/speed_vs_error.png", caption="../report/speed_vs_error.rst",
                   category="Accuracy"),
    localrule: True
    script:
        "../scripts/accuracy_summary.py"
