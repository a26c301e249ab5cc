# bandsim: one command for each job. Each installs what it needs first (into .venv).
#   make study       the default study (config/sweep.yaml) -> results/default/, ending with its report
#                    results/default/report.html and its table results/default/summary/summary.md
#   make test        the default test suite (< 10 min on 2 cores)
#   make test-slurm  the cluster test: starts a local one-node SLURM, runs the smoke study through it
#   make test-slow   the slow tests
#   make bench       the throughput table (benchmarks/throughput.py)
#   make docs        regenerate the parameter table of docs/parameters.md from bandsim.params and every
#                    docs table of measured figures from the kept files of docs/data (bandsim docs);
#                    writes nothing under docs/data
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: install study test test-slurm test-slow bench accuracy docs

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,workflow]'
	touch $@

study: install
	$(BIN)/snakemake --cores 2 --report results/default/report.html --report-after-run

accuracy: install
	$(BIN)/snakemake --cores 2 accuracy

test: install
	$(BIN)/pytest

test-slurm: install
	$(BIN)/pytest -m slurm

test-slow: install
	$(BIN)/pytest -m slow

bench: install
	$(BIN)/python benchmarks/throughput.py

docs: install
	{ sed '/^| key |/,$$d' docs/parameters.md; $(BIN)/bandsim params --format markdown; } > docs/parameters.md.tmp
	mv docs/parameters.md.tmp docs/parameters.md
	$(BIN)/bandsim docs --write
