# Speed against error (docs/accuracy.md): `snakemake --cores 2 accuracy`.
# Settings from config/accuracy.yaml (or the file named by BANDSIM_ACCURACY_CONFIG).

import yaml

import bandsim.accuracy as accuracy

ACC_FILE = os.environ.get("BANDSIM_ACCURACY_CONFIG", "config/accuracy.yaml")
with open(ACC_FILE) as _fh:
    ACC = yaml.safe_load(_fh)
ACC_SETTINGS = [s.name for s in accuracy.settings_from_config(ACC)]


rule accuracy:
    localrule: True
    input:
        "results/accuracy/speed_vs_error.csv",
        "results/accuracy/speed_vs_error.png",


rule accuracy_contact:
    # Contact-level errors of every setting (bandsim collide against the analytical law).
    input:
        numba_cache=ancient("results/.numba_cache.done"),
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
        numba_cache=ancient("results/.numba_cache.done"),
    output:
        "results/accuracy/drum/{setting}_s{seed}.json",
    log:
        "results/logs/accuracy/{setting}_s{seed}.log",
    wildcard_constraints:
        setting="|".join(ACC_SETTINGS),
        seed=r"\d+",
    threads: 1
    script:
        "../scripts/accuracy_drum.py"


rule accuracy_summary:
    # Means over seeds with 95 % intervals, differences from the reference, and the figure.
    input:
        contact="results/accuracy/contact.csv",
        drum=expand("results/accuracy/drum/{setting}_s{seed}.json", setting=ACC_SETTINGS,
                    seed=ACC["seeds"]),
    output:
        csv="results/accuracy/speed_vs_error.csv",
        png=report("results/accuracy/speed_vs_error.png", caption="../report/speed_vs_error.rst",
                   category="Accuracy"),
    localrule: True
    script:
        "../scripts/accuracy_summary.py"
