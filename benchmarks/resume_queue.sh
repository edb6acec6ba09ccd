#!/usr/bin/env bash
# Starts (or resumes) the declared comparison's queue and its committer in the background, from a
# worktree at the frozen commit, made when missing; does nothing for one already running.
#
#   benchmarks/resume_queue.sh [FROZEN_WORKTREE]      # default: ../family beside this checkout
#
# The queue (run_family.sh) skips finished trials and resumes checkpointed ones, those parked by
# the last session (benchmarks/park_trials.py --park) unpacked first where this machine has no
# checkpoint of them; its log is runs/family.log, the committer's (commit_finished.sh)
# runs/commit_finished.log. Before a session ends: `python benchmarks/park_trials.py --park`.
# A git index.lock left by a killed session is removed when no git command or committer runs.
set -euo pipefail
cd "$(dirname "$0")/.."
main=$PWD
worktree=${1:-$(dirname "$main")/family}
python=${PYTHON:-$main/.venv/bin/python}
[ -x "$python" ] || make .venv/.installed
frozen=$("$python" -c "from mol_torchrl.reporting.family import FROZEN; print(FROZEN)")
if [ ! -d "$worktree" ]; then
  git worktree add --detach "$worktree" "$frozen"
fi
[ "$(git -C "$worktree" rev-parse HEAD)" = "$frozen" ] \
  || { echo "$worktree is not at the frozen commit $frozen" >&2; exit 1; }
mkdir -p runs
if pgrep -f "benchmarks/run_family.sh" >/dev/null; then
  echo "the queue is already running"
else
  "$python" benchmarks/park_trials.py --unpark || echo "parked trials not unpacked: they start again"
  nohup benchmarks/run_family.sh "$worktree" "$main" >> runs/family.log 2>&1 &
  echo "queue started from $worktree (runs/family.log)"
fi
if pgrep -f "benchmarks/commit_finished.sh" >/dev/null; then
  echo "the committer is already running"
else
  lock=$(git rev-parse --git-path index.lock)
  if [ -e "$lock" ] && ! pgrep -x git >/dev/null; then
    rm -f "$lock"  # left by a git command killed with the last session: it would block every commit
    echo "removed a stale $lock"
  fi
  nohup benchmarks/commit_finished.sh >> runs/commit_finished.log 2>&1 &
  echo "committer started (runs/commit_finished.log)"
fi
