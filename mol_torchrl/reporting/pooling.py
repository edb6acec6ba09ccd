"""Which trials may be pooled in one cell: those trained by the same code. A trial's metrics.json
carries the provenance of the process that finished it (``provenance``) and of the one that started
it (``provenance_start``); trials from different commits are pooled only where the commits are
declared equivalent (``benchmarks/bit_identity.py`` showed they train bit-identically), and the
report names every cell's commits and hosts.

Examples:
    >>> t = {"method": "random", "scenario": "run", "seed": 0,
    ...      "metrics": {"provenance": {"commit": "abc", "dirty": False, "hostname": "h1", "cpu_model": "X"}}}
    >>> cell_provenance([t])
    {'commits': ['abc'], 'hosts': ['h1 (X)'], 'dirty': False, 'seeds_by_host': {'h1 (X)': [0]}}
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping

UNKNOWN = "unknown (written before provenance was recorded)"


def _records(trial: dict) -> list[dict]:
    metrics = trial["metrics"]
    return [r for r in (metrics.get("provenance_start"), *metrics.get("provenance_resumed", []),
                        metrics.get("provenance")) if r]


def trial_commits(trial: dict) -> set[str]:
    """The commits of every process that trained the trial (start, resumes, finish)."""
    return {r.get("commit") or UNKNOWN for r in _records(trial)} or {UNKNOWN}


def host(record: dict) -> str:
    """A record's machine: its host name and CPU model, and its boot where the record has one (one
    host name can be many machines: see ``mol_torchrl.provenance``)."""
    boot = f", boot {record['boot_id'][:8]}" if record.get("boot_id") else ""
    return f"{record.get('hostname', '?')} ({record.get('cpu_model', '?')}{boot})"


def hosts_line(trials: list[dict]) -> list[str]:
    """What the hosts column can tell apart: where records hold no boot id, machines that share a
    host name and CPU model are one entry."""
    records = [_records(t) for t in trials]
    unbooted = sum(not own or not all(r.get("boot_id") for r in own) for own in records)
    if not unbooted:
        return []
    return [f"Hosts: each record's host name and CPU model (and boot, where recorded); {unbooted} of {len(trials)} "
            "trials' records hold no boot id (their commit predates it): for them, machines that share a host name "
            "and CPU model are one entry.", ""]


def cell_provenance(runs: list[dict]) -> dict:
    """The commits and hosts of a cell's trials, whether any ran from a dirty tree, and which seeds
    each host ran: a trial resumed on another machine (its checkpoint parked, or extended) is listed
    under every host that trained part of it."""
    hosts = defaultdict(list)
    for trial in runs:
        own = {host(r) for r in _records(trial)} or {UNKNOWN}
        for name in own:
            hosts[name].append(trial["seed"])
    return {"commits": sorted(set().union(*(trial_commits(t) for t in runs))),
            "hosts": sorted(hosts),
            "dirty": any(r.get("dirty") for t in runs for r in _records(t)),
            "seeds_by_host": {h: sorted(s) for h, s in sorted(hosts.items())}}


def check_poolable(cells: Mapping[tuple[str, str], list[dict]], equivalent: Mapping[str, str] | None = None) -> None:
    """Refuse (ValueError, naming the cell and the commits) any cell whose trials were trained by
    different code: more than one commit once each is mapped to its declared equivalent, an unknown
    commit beside a known one, or a dirty tree."""
    equivalent = dict(equivalent or {})
    for (method, scenario), runs in cells.items():
        info = cell_provenance(runs)
        canonical = {equivalent.get(c, c) for c in info["commits"]}
        if len(canonical) > 1:
            raise ValueError(f"{method} / {scenario}: its trials come from commits {info['commits']}, not declared "
                             "equivalent (benchmarks/bit_identity.py between them, then declare it): not pooled.")
        if info["dirty"]:
            raise ValueError(f"{method} / {scenario}: a trial ran from a dirty tree; its code is not a commit's.")
