# bandsim: one command for each job. Each installs what it needs first (into .venv).
#   make study       the default study (config/sweep.yaml) -> results/default/, ending with its report
#                    results/default/report.html and its table results/default/summary/summary.md
#   make test        the default test suite (< 10 min on 2 cores)
#   make test-slurm  the cluster test: starts a local one-node SLURM, runs the smoke study through it
#   make test-browser  the smoke study's report opened in headless Chromium (tests/test_browser.py);
#                    installs Debian's chromium and the Vulkan loader of OVITO's renderer (apt-get, as
#                    root) and Playwright (pip) first
#   make test-slow   the slow tests
#   make bench       the throughput table (benchmarks/throughput.py)
#   make docs        regenerate the parameter table of docs/parameters.md from bandsim.params and every
#                    docs table of measured figures from the kept files of docs/data (bandsim docs);
#                    writes nothing under docs/data
VENV ?= .venv
BIN := $(VENV)/bin

.PHONY: install study test test-slurm test-slow test-browser system-packages bench accuracy docs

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

# Debian's packages the browser test needs: the browser, and the Vulkan loader with its software
# driver (lavapipe: no GPU) that OVITO's ray tracer needs to render the 3-D views
SYSTEM_PACKAGES := chromium libvulkan1 mesa-vulkan-drivers

system-packages:
	@missing="$$(for p in $(SYSTEM_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed$$' || echo $$p; done)"; \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages: $$missing"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $$missing; \
	fi

$(VENV)/.installed-browser: $(VENV)/.installed
	$(BIN)/pip install --quiet -e '.[test,workflow,browser]'
	touch $@

test-browser: system-packages $(VENV)/.installed-browser
	$(BIN)/pytest -m browser -n 0

bench: install
	$(BIN)/python benchmarks/throughput.py

docs: install
	{ sed '/^| key |/,$$d' docs/parameters.md; $(BIN)/bandsim params --format markdown; } > docs/parameters.md.tmp
	mv docs/parameters.md.tmp docs/parameters.md
	$(BIN)/bandsim docs --write
