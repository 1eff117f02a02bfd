"""Choose the tests of the default tier from a cold run's costs (a tool, not a test).

The README's test command must finish within its budget on a fresh checkout, where the test
cache (tests/cache.py) starts empty: a test then costs its own time and the cache entries it
needs that no other default-tier test needs too. From one cold run of the default tier with
``--durations=0`` and ``EXOTRAJ_TEST_CACHE_LOG=LOG``:

- an entry costs its CPU seconds without the entries computed inside it (the log's
  ``computed`` lines); it needs the entries its computation asked for (``use`` lines with it as
  the parent), transitively;
- a test function (all its parameters: the unit a marker moves) needs the entries its calls
  ask for directly, and those its module's fixtures ask for (a fixture is set up once per
  module, so every test of the module is taken to need them);
- its own cost is its duration minus the CPU of the entries it computed.

Greedy: move the unit, or the group of all the units that need one entry, with the largest
saving per unit until the default tier costs at most BUDGET_S.

Usage: ``python tests/tiers.py DURATIONS LOG BUDGET_S [--keep NODE ...]``: prints the test
functions to mark ``acceptance``, the largest savings first, and the default tier's cost.
"""

from __future__ import annotations

import argparse
import collections
import re
from pathlib import Path


def _unit(test: str) -> str:
    """``path::function`` of a pytest id with its phase and parameters stripped."""
    test = re.sub(r" \((setup|call|teardown)\)$", "", test)
    return re.sub(r"\[.*$", "", test)


def _durations(path: Path) -> collections.Counter[str]:
    out: collections.Counter[str] = collections.Counter()
    for line in path.read_text().splitlines():
        m = re.match(r"\s*([\d.]+)s (call|setup|teardown)\s+(\S+)", line)
        if m:
            out[_unit(m[3])] += float(m[1])
    return out


def _read_log(path: Path) -> tuple[dict[str, float], dict[str, set[str]], dict[str, set[str]],
                                   dict[str, set[str]], collections.Counter[str]]:
    """(entry -> own CPU s, entry -> entries it needs, unit -> entries its calls need, file
    -> entries its fixtures need, unit -> CPU s of the entries it computed at the top)."""
    own: dict[str, float] = {}
    children: dict[str, set[str]] = collections.defaultdict(set)
    direct: dict[str, set[str]] = collections.defaultdict(set)
    setup: dict[str, set[str]] = collections.defaultdict(set)  # file -> fixture entries
    computed: collections.Counter[str] = collections.Counter()
    for line in path.read_text().splitlines():
        kind, entry, parent, test, *seconds = line.split("\t")
        if parent != "-":
            children[parent].add(entry)
        elif test != "-":
            (setup[test.split("::")[0]] if test.endswith("(setup)")
             else direct[_unit(test)]).add(entry)
        if kind == "computed":
            own[entry] = max(own.get(entry, 0.0), float(seconds[1]))
            if parent == "-":
                computed[_unit(test)] += float(seconds[0])
    return own, children, direct, setup, computed


def _closure(entries: set[str], children: dict[str, set[str]]) -> set[str]:
    out, todo = set(), list(entries)
    while todo:
        e = todo.pop()
        if e not in out:
            out.add(e)
            todo.extend(children.get(e, ()))
    return out


def choose(durations: collections.Counter[str], log: Path, budget_s: float,
           keep: set[str]) -> tuple[list[tuple[float, str]], float]:
    """The units to move (saving, unit) and the cost of the default tier left."""
    entry_cost, children, direct, setup, computed = _read_log(log)
    units = set(durations) | set(direct)
    own = {u: max(durations.get(u, 0.0) - computed.get(u, 0.0), 0.0) for u in units}
    needs = {u: _closure(direct.get(u, set()) | setup.get(u.split("::")[0], set()), children)
             for u in units}
    users: dict[str, set[str]] = collections.defaultdict(set)
    for u in units:
        for e in needs[u]:
            users[e].add(u)
    default = set(units)

    def saving(group: frozenset[str]) -> float:
        freed = set().union(*(needs[u] for u in group))
        return (sum(own[u] for u in group)
                + sum(entry_cost.get(e, 0.0) for e in freed if users[e] <= group))

    total = sum(own.values()) + sum(entry_cost.get(e, 0.0) for e in users)
    moved: list[tuple[float, str]] = []
    while total > budget_s:
        candidates = {frozenset([u]) for u in default - keep}
        candidates |= {frozenset(users[e]) for e in users
                       if users[e] and not users[e] & keep}
        best = max(candidates, key=lambda g: saving(g) / len(g), default=None)
        if best is None or saving(best) <= 0.0:
            break
        s = saving(best)
        for u in best:
            default.discard(u)
            for e in needs[u]:
                users[e].discard(u)
            moved.append((s / len(best), u))
        total -= s
    return moved, total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("durations", type=Path)
    parser.add_argument("log", type=Path)
    parser.add_argument("budget_s", type=float)
    parser.add_argument("--keep", nargs="*", default=[])
    args = parser.parse_args()
    moved, total = choose(_durations(args.durations), args.log, args.budget_s,
                          {_unit(k) for k in args.keep})
    for s, unit in moved:
        print(f"{s:8.1f} {unit}")
    print(f"# default tier: {total:.0f} s after moving {len(moved)} test functions")


if __name__ == "__main__":
    main()
