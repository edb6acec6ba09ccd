#!/usr/bin/env bash
# Commits the declared family's trials as they finish, beside the running queue (run_family.sh),
# so that a session that stops loses no finished trial:
#
#   nohup benchmarks/commit_finished.sh >> runs/commit_finished.log 2>&1 &
#
# Every few minutes: each family trial with a metrics.json not yet committed gets its records
# (metrics.json, config.json: nothing else, as the protocol says) committed alone; then the budget
# sensitivity's source archives (run_sensitivity.py --archive) and the regenerated partial report.
# `git commit -- PATHS` commits those paths only, whatever else is staged in this checkout.
set -uo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-.venv/bin/python}
trials=benchmarks/results/family/trials
every=${EVERY:-300}

commit() {  # message, paths...: retried while another git command holds the index
  local message=$1; shift
  for _ in 1 2 3 4 5; do
    git add -- "$@" && git commit -q -m "$message" -- "$@" && return 0
    sleep 10
  done
  echo "$(date -u +%FT%TZ) could not commit: $message" >&2
  return 1
}

while true; do
  new=0
  for metrics in "$trials"/*/metrics.json; do
    [ -e "$metrics" ] || continue
    git ls-files --error-unmatch "$metrics" >/dev/null 2>&1 && continue
    dir=$(dirname "$metrics")
    name=$(basename "$dir")
    frozen=$("$python" -c "import json,sys; print(json.load(open(sys.argv[1]))['provenance']['commit'][:7])" "$dir/config.json" 2>/dev/null || echo "?")
    commit "Family trial $name finished (frozen $frozen)" "$metrics" "$dir/config.json" \
      && echo "$(date -u +%FT%TZ) committed $name" && new=1
  done
  if [ "$new" = 1 ]; then
    "$python" benchmarks/run_sensitivity.py --archive >/dev/null \
      && [ -n "$(git status --porcelain -- benchmarks/results/sensitivity/sources)" ] \
      && commit "Budget sensitivity: source archives of the finished family trials (run_sensitivity.py --archive)" \
        benchmarks/results/sensitivity/sources
    count=$(git ls-files "$trials/*/metrics.json" | wc -l)
    "$python" recipes/compare.py --preset family --report-only >/dev/null \
      && commit "Family report regenerated ($count of 125): python recipes/compare.py --preset family --report-only" \
        benchmarks/README.md benchmarks/results/family/family.md benchmarks/results/family/report.md \
        benchmarks/results/family/figures
  fi
  sleep "$every"
done
