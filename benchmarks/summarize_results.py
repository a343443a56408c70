"""Markdown tables from the JSON lines of the earlier results files (``results/foundation``,
``results/memory``, ... : rows named by composer, written by the sweep script that ``simplearm eval``
replaced; ``simplearm report`` reads the protocol's own files).

    python benchmarks/summarize_results.py results/memory/*.jsonl

One row per (task, agent, images, executor, machine file): successes with a Wilson 95% interval,
episodes whose memory matched the oracle at every decisive read, mean decisions and failure kinds.
``--suites`` prints instead one row per task, by suite, with the oracle, the memoryless composer and
the memory side by side (clean images; the files' episodes pooled per executor).
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

from simplearm_gym.envs.registration import SUITES
from simplearm_gym.eval.stats import wilson

TASK_ORDER = [t for tasks in SUITES.values() for t in tasks]


def cell(rs) -> str:
    if not rs:
        return "-"
    k = sum(r["success"] for r in rs)
    return f"{k}/{len(rs)}" + ("" if k == len(rs) else f" ({100 * k / len(rs):.0f}%)")


def suite_table(rows) -> None:
    """Suite, task, then oracle | memoryless | memory | memory accurate, per executor."""
    latest = {}  # an episode run again in a later file replaces the earlier result
    for r in rows:
        if r.get("noise", "clean") == "clean":
            latest[(r["executor"], r["task"], r["composer"], r["split"], r["episode"])] = r
    by = collections.defaultdict(list)
    for r in latest.values():
        by[(r["executor"], r["task"], r["composer"])].append(r)
    for executor in sorted({k[0] for k in by}):
        print(f"\n{executor} executor\n")
        print("| suite | task | oracle | memoryless | memoryless + MemoryWrapper | memory accurate |")
        print("|---|---|---|---|---|---|")
        for suite, tasks in SUITES.items():
            for t in tasks:
                mem = by.get((executor, t, "memory"), [])
                if not any(by.get((executor, t, c)) for c in ("oracle", "current_view", "memory")):
                    continue
                scored = [r["memory_accurate"] for r in mem if r.get("memory_accurate") is not None]
                acc = f"{sum(scored)}/{len(scored)}" if scored else "-"
                print(
                    f"| {suite} | {t} | {cell(by.get((executor, t, 'oracle'), []))} | "
                    f"{cell(by.get((executor, t, 'current_view'), []))} | {cell(mem)} | {acc} |"
                )


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--suites", action="store_true", help="the suite table instead of one row per file")
    a = ap.parse_args()
    groups = collections.defaultdict(list)
    rows = []
    for f in a.files:
        for line in Path(f).open():
            if line.strip():
                r = json.loads(line)
                rows.append(r)
                key = (r["task"], r["composer"], r.get("noise", "clean"), r["executor"], Path(f).name)
                groups[key].append(r)
    if a.suites:
        return suite_table(rows)
    order = {t: i for i, t in enumerate(TASK_ORDER)}
    print("| task | agent | images | executor | file | success | 95% CI | memory accurate | decisions | failures |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for key in sorted(groups, key=lambda k: (order.get(k[0], 99), k[4], k[2], k[1])):
        rs = groups[key]
        k = sum(r["success"] for r in rs)
        lo, hi = wilson(k, len(rs))
        scored = [r["memory_accurate"] for r in rs if r.get("memory_accurate") is not None]
        acc = f"{sum(scored)}/{len(scored)}" if scored else "-"
        fails = collections.Counter(r["status"] for r in rs if not r["success"])
        eps = sorted(r["episode"] for r in rs)
        print(
            f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {key[4]} | {k}/{len(rs)} = {100 * k / len(rs):.0f}% | "
            f"[{100 * lo:.0f}, {100 * hi:.0f}] | {acc} | {sum(r['decisions'] for r in rs) / len(rs):.1f} | "
            f"{dict(fails) or '-'} |" + ("" if eps == list(range(len(eps))) else f" episodes {eps[0]}-{eps[-1]}")
        )


if __name__ == "__main__":
    main()
