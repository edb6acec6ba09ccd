#!/usr/bin/env bash
# The rough-terrain comparison's queue (benchmarks/protocol_rough.md), after the family's queue has
# finished, run from a worktree at its frozen commit (named in the protocol's "Frozen commit" line
# before the first trial), writing its trials into this checkout (committed as they finish):
#
#   git worktree add /work/rough <the frozen commit>
#   nohup benchmarks/run_rough.sh /work/rough "$PWD" >> runs/rough.log 2>&1 &
#
# Rerun it after a stop: finished trials are skipped, checkpointed and parked ones resume. Two trials at a
# time, one MuJoCo thread each, seed by seed across the four cells (the first three seeds: the pilot).
set -euo pipefail
frozen=$(cd "$1" && pwd)
main=$(cd "$2" && pwd)
python=${PYTHON:-$main/.venv/bin/python}
named=$(sed -n 's/^- Frozen commit: `\([0-9a-f]\{40\}\)`.*/\1/p' "$main/benchmarks/protocol_rough.md")
if [ -z "$named" ]; then
  echo "benchmarks/protocol_rough.md names no frozen commit yet: name it there (compare.py reads it too)" >&2
  exit 1
fi
if [ "$(printf '%s\n' "$named" | wc -l)" -ne 1 ]; then
  echo "benchmarks/protocol_rough.md names more than one frozen commit: $(echo $named)" >&2
  exit 1
fi
cd "$frozen"
if [ "$(git rev-parse HEAD)" != "$named" ]; then
  echo "$frozen is at $(git rev-parse HEAD), not the frozen commit $named" >&2
  exit 1
fi
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "$frozen has changes to tracked files: the trials would not be the frozen commit's" >&2
  exit 1
fi
# the trials the last session parked (benchmarks/park_trials.py --park), unpacked where this machine has no checkpoint
"$python" "$main/benchmarks/park_trials.py" --unpark || echo "parked trials not unpacked: they start again"
export PYTHONPATH=$frozen  # the frozen commit's package, whatever the venv has installed
"$python" recipes/compare.py --preset rough --out "$main/benchmarks/results/rough" --no-section
