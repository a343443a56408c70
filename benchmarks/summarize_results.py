"""Markdown tables from the JSON lines that ``composer_success.py`` writes.

    python benchmarks/summarize_results.py results/memory/*.jsonl

One row per (task, agent, images, executor, machine file): successes with a Wilson 95% interval,
episodes whose memory matched the oracle at every decisive read, mean decisions and failure kinds.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

from composer_success import wilson

TASK_ORDER = ["ButtonUnmaskSwap", "SwingXtimes", "PatternLock"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    groups = collections.defaultdict(list)
    for f in a.files:
        for line in Path(f).open():
            if line.strip():
                r = json.loads(line)
                key = (r["task"], r["composer"], r.get("noise", "clean"), r["executor"], Path(f).name)
                groups[key].append(r)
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
        print(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {key[4]} | {k}/{len(rs)} = {100 * k / len(rs):.0f}% | "
              f"[{100 * lo:.0f}, {100 * hi:.0f}] | {acc} | {sum(r['decisions'] for r in rs) / len(rs):.1f} | "
              f"{dict(fails) or '-'} |" + ("" if eps == list(range(len(eps))) else f" episodes {eps[0]}-{eps[-1]}"))


if __name__ == "__main__":
    main()
