"""How long the instruction compiler takes, per instruction, on every rewording and canonical text.

    .venv/bin/python benchmarks/compile_time.py

Prints the median and 95th percentile over all filled rewordings (both halves and the development
sets) for a cold process-level cache (every cache cleared before each call: the first episode of
a process) and a warm one (the same instruction compiled again, as on every later reset), for the
reader with spaCy's parse and for the lexical reader alone, measured in the same run, and the time
it takes to load the parser once per process.  The compiler runs once per episode, at reset; the
composers read the same cached reading per step.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import rewording_accuracy as ra  # noqa: E402

from simplearm_gym.memory import syntax  # noqa: E402
from simplearm_gym.memory.language import correct, lexical_reading, read_instruction  # noqa: E402
from simplearm_gym.memory.spec import compile_instruction  # noqa: E402


def texts() -> list[str]:
    fmt = ra.SlotFormatter()
    entries = ra.load() + [e for p in sorted((HERE / "rewordings").glob("rewordings_dev*.jsonl")) for e in ra.load(p)]
    out = [fmt.format(e["template"], **v) for e in entries for v in ra.VALUE_SETS if ra._applies(e["applies"], v)]
    out += [fmt.format(t, **v) for conds in ra.CANONICAL.values() for t in conds.values() for v in ra.VALUE_SETS]
    return out


def timings(all_texts) -> tuple[list[float], list[float]]:
    cold, warm = [], []
    for text in all_texts:
        read_instruction.cache_clear()
        correct.cache_clear()
        syntax.parse.cache_clear()
        t0 = time.perf_counter()
        compile_instruction(text)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        compile_instruction(text)
        warm.append(time.perf_counter() - t0)
    return cold, warm


def main():
    all_texts = texts()
    t0 = time.perf_counter()
    loaded = syntax.pipeline() is not None
    if loaded:
        print(f"parser load (once per process): {time.perf_counter() - t0:.2f} s")
    results = {}
    if loaded:
        results["syntax reader"] = timings(all_texts)
    with lexical_reading():
        results["lexical reader"] = timings(all_texts)
    for reader, (cold, warm) in results.items():
        for name, xs in (("cold cache", cold), ("warm cache", warm)):
            xs = sorted(xs)
            print(
                f"{reader}, {name}: median {1e3 * statistics.median(xs):.2f} ms, "
                f"p95 {1e3 * xs[int(0.95 * len(xs))]:.2f} ms over {len(xs)} instructions"
            )
    if len(results) == 2:
        ratio = statistics.median(results["syntax reader"][0]) / statistics.median(results["lexical reader"][0])
        print(f"cold median, syntax / lexical: {ratio:.1f}x")


if __name__ == "__main__":
    main()
