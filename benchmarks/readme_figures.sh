#!/usr/bin/env bash
# The runs behind the README's speed figures, one after the other on an otherwise idle machine:
# the peer benchmark (bandsim and LAMMPS, 1 and 2 cores, dt = t_c/30 and t_c/10), the throughput
# table at 3,000-50,000 grains, and the per-kernel profiles after and before issue 9.
#   benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]
# OLD_SRC: src/ of a checkout of the engine before issue 9 (git worktree add /tmp/old 927e568);
# without it the "before" profile is skipped. Writes OUT_DIR/*.json and prints the tables.
set -euo pipefail
out=${1:?usage: benchmarks/readme_figures.sh OUT_DIR [OLD_SRC]}
old=${2:-}
mkdir -p "$out"
py=${PYTHON:-python}
$py benchmarks/lammps/peer_benchmark.py --grains 13000 --cores 1 2 --dt-fractions 30 10 --json "$out/peer_benchmark.json"
$py benchmarks/throughput.py --grains 3000 13000 50000 --threads 1 2 --json "$out/throughput.json"
for n in 3000 13000 50000; do
  for t in 1 2; do
    NUMBA_NUM_THREADS=$t $py -m bandsim.cli bench --profile --grains $n --threads $t --json > "$out/profile_after_${n}_t$t.json"
  done
  if [ -n "$old" ]; then
    PYTHONPATH="$old" $py benchmarks/profile_before.py --grains $n --json > "$out/profile_before_${n}.json"
  fi
done
echo "written: $(ls "$out")"
