#!/usr/bin/env bash
# The declared comparison's queue (benchmarks/protocol.md), run from a worktree at the frozen
# commit, writing its trials into this checkout (where they are committed as they finish):
#
#   git worktree add /work/family "$(git log --diff-filter=A --format=%H -- benchmarks/protocol.md)"
#   nohup benchmarks/run_family.sh /work/family "$PWD" >> runs/family.log 2>&1 &
#   nohup benchmarks/commit_finished.sh >> runs/commit_finished.log 2>&1 &   # commits each finished trial
#
# Rerun it after a stop: finished trials are skipped, checkpointed ones resume. First the two
# exploratory adr+episodes runs on seed 50 (do its bounds move?), then the family's declared
# cells, seed index by seed index across them; then the budget sensitivity (its run half first),
# before the exploratory nominal cells, which the protocol cuts first when compute runs short.
# Two trials at a time, one MuJoCo thread each. To change this file while it runs, write the new
# version elsewhere and mv it over (bash reads the running script from the file it opened, by
# offset: an edit in place can make it go on mid-line), then restart the queue to take it up.
set -euo pipefail
frozen=$(cd "$1" && pwd)
main=$(cd "$2" && pwd)
python=${PYTHON:-$main/.venv/bin/python}
cd "$frozen"
if [ -n "$(git status --porcelain --untracked-files=no)" ]; then
  echo "$frozen has changes to tracked files: the trials would not be the frozen commit's" >&2
  exit 1
fi
export PYTHONPATH=$frozen  # the frozen commit's package, whatever the venv has installed
"$python" recipes/compare.py --methods adr+episodes --scenarios nominal limited --seeds 50 --trial-preset quick \
  --trial-args "--threads 1" --workers 2 --out "$main/benchmarks/results/adr-episodes-seed50" --no-section \
  || echo "the seed-50 runs' report failed; their trials are what matters: going on"
# a stage that fails (a trial failed three times: reported missing) does not stop the next
"$python" recipes/compare.py --preset family --scenarios limited back run --out "$main/benchmarks/results/family" \
  --no-section || echo "the declared cells' run ended with a failure; going on"
PYTHONPATH=$main "$python" "$main/benchmarks/run_sensitivity.py" --frozen "$frozen" --no-section \
  || echo "the budget sensitivity ended with a failure; going on"  # this checkout's runner, the frozen recipe
"$python" recipes/compare.py --preset family --out "$main/benchmarks/results/family" --no-section
