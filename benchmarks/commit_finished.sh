#!/usr/bin/env bash
# Commits the declared family's trials, the budget sensitivity's extensions and the rough-terrain
# comparison's trials as they finish, beside the running queue (run_family.sh, then run_rough.sh),
# so that a session that stops loses no finished trial:
#
#   nohup benchmarks/commit_finished.sh >> runs/commit_finished.log 2>&1 &
#
# Every few minutes: each finished trial whose records differ from HEAD's (a family or rough trial
# once its metrics.json exists; an extension once its metrics.json records the extended budget) gets its
# metrics.json and config.json committed alone, as the protocol says (with the removal of its
# parked checkpoint, benchmarks/park_trials.py, where it has one); then the sensitivity's
# source archives (run_sensitivity.py --archive) and the regenerated partial reports. Only the
# paths named are committed (`git commit -- PATHS`), but each with its whole working-tree
# content: so a report is regenerated and committed only while the code that writes it has no
# uncommitted changes and benchmarks/README.md none outside the report's own section (what a
# killed pass left half-written is simply written again); nothing is committed while a merge or
# rebase is under way; a failed commit is unstaged again and retried on the next pass.
set -uo pipefail
cd "$(dirname "$0")/.."
python=${PYTHON:-.venv/bin/python}
family=benchmarks/results/family
sensitivity=benchmarks/results/sensitivity
rough=benchmarks/results/rough
every=${EVERY:-300}
extended=$("$python" -c "from mol_torchrl.reporting.sensitivity import TOTAL; print(TOTAL)")
declared=$("$python" -c "import runpy; c = runpy.run_path('recipes/compare.py')
print(*(sum(len(seeds) for seeds in c['declared'](c[stage][0]).values()) for stage in ('FAMILY', 'ROUGH')))")
read -r family_declared rough_declared <<< "$declared"  # the protocols' trials: 125 and 20
family_report=(benchmarks/README.md "$family/family.md" "$family/report.md" "$family/figures")
sensitivity_report=(benchmarks/README.md "$sensitivity/report.md" "$sensitivity/eval_curves.png")
rough_report=(benchmarks/README.md "$rough/rough.md" "$rough/report.md" "$rough/figures")
code=(mol_torchrl recipes benchmarks/run_sensitivity.py)

log() { echo "$(date -u +%FT%TZ) $*"; }

busy() {  # a merge, rebase, cherry-pick or revert of someone's own is under way
  local git_dir; git_dir=$(git rev-parse --git-dir)
  [ -e "$git_dir/MERGE_HEAD" ] || [ -d "$git_dir/rebase-merge" ] || [ -d "$git_dir/rebase-apply" ] \
    || [ -e "$git_dir/CHERRY_PICK_HEAD" ] || [ -e "$git_dir/REVERT_HEAD" ]
}

changed() { [ -n "$(git status --porcelain --untracked-files=all -- "$@")" ]; }  # differs from HEAD

commit() {  # message, paths...: retried while another git command holds the index; unstaged on failure
  local message=$1 kept=() path; shift
  for path in "$@"; do  # a path with no file on disk or in git (a figure not drawn yet) would fail `git add`
    [ -n "$(git ls-files --cached --others --exclude-standard -- "$path" 2>/dev/null)" ] && kept+=("$path")
  done
  (( ${#kept[@]} )) || return 0  # nothing to commit (`git commit --` alone would commit the whole index)
  set -- "${kept[@]}"
  for _ in 1 2 3; do
    git add -- "$@" 2>/dev/null && git commit -q -m "$message" -- "$@" && return 0
    sleep 10
  done
  git reset -q -- "$@" 2>/dev/null
  log "could not commit (retried next pass): $message" >&2
  return 1
}

finished() {  # trial directory, simulations it must record
  "$python" -c "import sys; from mol_torchrl.trials import finished; sys.exit(not finished(sys.argv[1], int(sys.argv[2])))" "$1" "$2"
}

own_section_only() {  # section: whether benchmarks/README.md differs from HEAD's inside that section only
  git show HEAD:benchmarks/README.md | "$python" -c "
import re, sys
section = re.compile(r'<!-- %s:start -->.*?<!-- %s:end -->' % ((re.escape(sys.argv[1]),) * 2), re.S)
head, work = sys.stdin.read(), open('benchmarks/README.md').read()
sys.exit(section.sub('', head).rstrip() != section.sub('', work).rstrip())" "$1"  # a new section is appended
}

report() {  # name, section, command, paths...: regenerate and commit a report unless someone's work is in progress
  local name=$1 section=$2 command=$3; shift 3
  if changed "${code[@]}" || ! own_section_only "$section"; then
    log "$name report not regenerated: uncommitted changes in its code or elsewhere in benchmarks/README.md (retried next pass)"
    return 1
  fi
  $command >/dev/null && { changed "$@" || return 0; } && commit "$name report regenerated: $command" "$@"
}

family_pending=1 sensitivity_pending=1  # at start, too: finishes what a stopped pass left
rough_pending=0  # no rough report before its first trial's records are committed
[ -n "$(git ls-files "$rough/trials/*/metrics.json")" ] && rough_pending=1
while true; do
  if busy; then sleep "$every"; continue; fi
  for metrics in "$family"/trials/*/metrics.json "$sensitivity"/trials/*/metrics.json "$rough"/trials/*/metrics.json; do
    [ -e "$metrics" ] || continue
    dir=$(dirname "$metrics") name=$(basename "$(dirname "$metrics")")
    case "$dir" in *.copying|*.unpacking|*.unparked) continue ;; esac
    changed "$metrics" "$dir/config.json" || continue
    if [[ $dir == "$sensitivity"/* ]]; then
      finished "$dir" "$extended" || continue  # a copy holds its family trial's records until extended
      what="Budget sensitivity: $name extended to $extended simulations" pending=sensitivity_pending study=sensitivity
    elif [[ $dir == "$rough"/* ]]; then
      what="Rough trial $name finished" pending=rough_pending study=rough
    else
      what="Family trial $name finished" pending=family_pending study=family
    fi
    parked=benchmarks/results/parked/$study/$name.tar.gz  # its checkpoint carried between machines: done with
    rm -f "$parked"
    frozen=$("$python" -c "import json,sys; print(json.load(open(sys.argv[1]))['provenance']['commit'][:7])" "$dir/config.json" 2>/dev/null || echo "?")
    commit "$what (frozen $frozen)" "$metrics" "$dir/config.json" "$parked" && log "committed $name" \
      && printf -v "$pending" 1
  done
  for parked in $(git ls-files "benchmarks/results/parked/*/*.tar.gz"); do  # parked after its trial's commit
    study=$(basename "$(dirname "$parked")") name=$(basename "$parked" .tar.gz)
    records=benchmarks/results/$study/trials/$name/metrics.json
    if [ -n "$(git ls-files -- "$records")" ] && ! changed "$records"; then
      rm -f "$parked"
      commit "Parked checkpoint of $name removed: the trial's records are committed" "$parked"
    fi
  done
  if [ "$family_pending" = 1 ]; then
    "$python" benchmarks/run_sensitivity.py --archive >/dev/null  # a no-op once every source is archived
    ! changed "$sensitivity/sources" \
      || commit "Budget sensitivity: source archives of the finished family trials (run_sensitivity.py --archive)" \
        "$sensitivity/sources"
    count=$(git ls-files "$family/trials/*/metrics.json" | wc -l)
    report "Family ($count of $family_declared)" family "$python recipes/compare.py --preset family --report-only" "${family_report[@]}" \
      && family_pending=0
  fi
  if [ "$sensitivity_pending" = 1 ]; then
    report "Budget sensitivity" sensitivity "$python benchmarks/run_sensitivity.py --report-only" "${sensitivity_report[@]}" \
      && sensitivity_pending=0
  fi
  if [ "$rough_pending" = 1 ]; then
    count=$(git ls-files "$rough/trials/*/metrics.json" | wc -l)
    report "Rough ($count of $rough_declared)" rough "$python recipes/compare.py --preset rough --report-only" \
      "${rough_report[@]}" && rough_pending=0
  fi
  sleep "$every"
done
