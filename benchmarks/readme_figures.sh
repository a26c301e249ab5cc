#!/usr/bin/env bash
# The runs behind the README's speed figures, one after the other on an otherwise idle machine:
# the peer benchmark (bandsim and LAMMPS from one bed, 1 and 2 cores, dt = t_c/30 and t_c/10),
# the throughput table with the per-kernel profile at 3,000, 13,000 and 50,000 grains (one bed
# per size, 1 and 2 threads), and the profile of the engine before issue 9.
#   benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]
# OLD_SRC: src/ of a checkout of the engine before issue 9 (git worktree add /tmp/old 927e568);
# without it the "before" profile is skipped (BEFORE_SIZES: its sizes, default 3000 13000 50000). Writes OUT_DIR/*.json and prints the tables.
set -euo pipefail
out=${1:?usage: benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]}
old=${2:-}
mkdir -p "$out"
py=${PYTHON:-python}
$py benchmarks/lammps/peer_benchmark.py --grains 13000 --cores 1 2 --dt-fractions 30 10 --json "$out/peer_benchmark.json"
$py benchmarks/throughput.py --grains 3000 13000 50000 --threads 1 2 --profile --json "$out/throughput.json"
if [ -n "$old" ]; then
  for n in ${BEFORE_SIZES:-3000 13000 50000}; do
    PYTHONPATH="$old" $py benchmarks/profile_before.py --grains $n --json > "$out/profile_before_${n}.json"
  done
fi
echo "written: $(ls "$out")"
