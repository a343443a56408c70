"""How long the instruction compiler takes, per instruction, on every rewording and canonical text.

    .venv/bin/python benchmarks/compile_time.py

Prints the median and 95th percentile over all filled rewordings (both halves and the development
sets) for a cold process-level cache (every cache cleared before each call: the first episode of
a process) and a warm one (the same instruction compiled again, as on every later reset).  The
compiler runs once per episode, at reset; the composers read the same cached reading per step.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import rewording_accuracy as ra  # noqa: E402

from simplearm_gym.memory.language import correct, read_instruction  # noqa: E402
from simplearm_gym.memory.spec import compile_instruction  # noqa: E402


def texts() -> list[str]:
    fmt = ra.SlotFormatter()
    entries = ra.load() + [e for p in sorted((HERE / "rewordings").glob("rewordings_dev*.jsonl")) for e in ra.load(p)]
    out = [fmt.format(e["template"], **v) for e in entries for v in ra.VALUE_SETS if ra._applies(e["applies"], v)]
    out += [fmt.format(t, **v) for conds in ra.CANONICAL.values() for t in conds.values() for v in ra.VALUE_SETS]
    return out


def main():
    all_texts = texts()
    cold, warm = [], []
    for text in all_texts:
        read_instruction.cache_clear()
        correct.cache_clear()
        t0 = time.perf_counter()
        compile_instruction(text)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        compile_instruction(text)
        warm.append(time.perf_counter() - t0)
    for name, xs in (("cold cache", cold), ("warm cache", warm)):
        xs = sorted(xs)
        print(
            f"{name}: median {1e3 * statistics.median(xs):.2f} ms, p95 {1e3 * xs[int(0.95 * len(xs))]:.2f} ms "
            f"over {len(xs)} instructions"
        )


if __name__ == "__main__":
    main()
