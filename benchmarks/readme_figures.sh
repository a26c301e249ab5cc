#!/usr/bin/env bash
# The runs behind docs/speed.md, one after the other on an otherwise idle machine: the peer
# benchmark (bandsim and LAMMPS from one bed, 1 and 2 cores, dt = t_c/30 and t_c/10), the
# throughput table with the per-stage profile at 3,000, 13,000 and 50,000 grains (one bed per size,
# 1 and 2 threads), the same at the study's t_c/10 with repeats, LAMMPS's faster set-ups
# (lammps_best.py), and the same table and profile of an earlier engine for the "before" columns.
#   benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]
# OLD_SRC: the src/ folder of a checkout of the earlier engine (e.g. git worktree add /tmp/old
# 34bf917; OLD_SRC=/tmp/old/src); without it the "before" columns are skipped. BEFORE_SIZES: the
# sizes timed with it (default 3000 13000). Writes OUT_DIR/*.json; benchmarks/readme_tables.py
# OUT_DIR prints the tables.
set -euo pipefail
out=${1:?usage: benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]}
old=${2:-}
mkdir -p "$out"
py=${PYTHON:-python}
$py benchmarks/lammps/peer_benchmark.py --grains 13000 --cores 1 2 --dt-fractions 30 10 --json "$out/peer_benchmark.json"
$py benchmarks/throughput.py --grains 3000 13000 50000 --threads 1 2 --profile --json "$out/throughput.json"
# the study's step: dt = t_c/10 on a flowing bed, three interleaved repeats (medians and ranges)
$py benchmarks/throughput.py --grains 3000 13000 50000 --threads 1 2 --dt-fraction 10 --profile --repeats 3 \
  --json "$out/throughput_tc10.json"
# LAMMPS's faster set-ups beside bandsim on one flowing bed, and two single-thread runs at once
$py benchmarks/lammps/lammps_best.py --grains 13000 --cores 1 2 --repeats 3 --side-by-side --profile \
  --json "$out/lammps_best.json" --workdir "$out/lammps_best"
if [ -n "$old" ]; then
  PYTHONPATH="$old" $py benchmarks/throughput.py --grains ${BEFORE_SIZES:-3000 13000} --threads 1 2 --profile \
    --json "$out/throughput_before.json"
fi
echo "written: $(ls "$out")"
