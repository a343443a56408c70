"""``simplearm rl report``: learning curves, final-success and throughput tables from a folder of runs."""

from __future__ import annotations

import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np

from ..eval.stats import mean_std, wilson
from .agents import RL_AGENTS
from .train import read_curve

CURVE_BINS = 8


def load_runs(folder: str | Path) -> list[dict]:
    """Every finished run under ``folder`` (its summary, plus its training curve)."""
    import json

    runs = []
    for f in sorted(Path(folder).glob("*/*/seed*/summary.json")):
        s = json.loads(f.read_text())
        s["curve"] = read_curve(f.parent / "curve.csv")
        runs.append(s)
    return runs


def _order(names) -> list[str]:
    return sorted(set(names), key=lambda a: (RL_AGENTS.index(a) if a in RL_AGENTS else len(RL_AGENTS), a))


def final_table(runs: list[dict]) -> str:
    """Test-split success per task and agent: mean and sample sd over seeds of each run's success
    rate, the pooled count with its Wilson 95% interval, and the number of seeds."""
    if not runs:
        return "(no finished runs)"
    cells = defaultdict(list)
    for r in runs:
        cells[r["task"], r["agent"]].append(r)
    tasks = sorted({r["task"] for r in runs})
    agents = _order(r["agent"] for r in runs)
    lines = ["| task | " + " | ".join(agents) + " |", "|---|" + "---|" * len(agents)]
    for t in tasks:
        row = [t]
        for a in agents:
            rs = cells.get((t, a))
            if not rs:
                row.append("–")
                continue
            m, sd = mean_std([100 * r["eval_success_rate"] for r in rs])
            k, n = sum(r["eval_successes"] for r in rs), sum(r["eval_episodes"] for r in rs)
            lo, hi = wilson(k, n)
            row.append(f"{m:.0f} ± {sd:.0f} ({k}/{n}, [{100 * lo:.0f}, {100 * hi:.0f}], {len(rs)} seeds)")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def throughput_table(runs: list[dict]) -> str:
    """Training environment steps per second per agent (mean over its runs), with the machine."""
    by = defaultdict(list)
    for r in runs:
        if r.get("steps_per_second"):
            by[r["agent"]].append(r)
    if not by:
        return "(no training runs)"
    lines = [
        "| agent | algorithm | steps/s (mean over runs, while they shared the machine) | min–max | runs | envs | "
        "machine (cpus) |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in _order(by):
        rs = by[a]
        v = [r["steps_per_second"] for r in rs]
        machines = sorted({f"{r['machine']} ({r['cpus']})" for r in rs})
        lines.append(
            f"| {a} | {rs[0]['algorithm']} | {np.mean(v):.2f} | {min(v):.2f}–{max(v):.2f} | {len(rs)} | "
            f"{', '.join(sorted({str(r['envs']) for r in rs}))} | {', '.join(machines)} |"
        )
    return "\n".join(lines)


def binned_curve(curve: list[tuple[int, int]], budget: int, bins: int = CURVE_BINS):
    """Success rate of the training episodes that ended in each of ``bins`` equal stretches of the
    budget (NaN where none ended), and the stretches' right edges."""
    edges = np.linspace(0, budget, bins + 1)
    rates = np.full(bins, np.nan)
    if curve:
        t = np.array([c[0] for c in curve])
        s = np.array([c[1] for c in curve], float)
        idx = np.clip(np.searchsorted(edges, t, side="left") - 1, 0, bins - 1)
        for b in range(bins):
            if (idx == b).any():
                rates[b] = s[idx == b].mean()
    return edges[1:], rates


def plot_curves(runs: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({r["task"] for r in runs})
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.6 * len(tasks), 3.6), squeeze=False)
    colors = dict(zip(RL_AGENTS, plt.cm.tab10.colors))
    for ax, task in zip(axes[0], tasks):
        rs = [r for r in runs if r["task"] == task]
        budget = max((r["steps"] for r in rs), default=1) or 1
        for a in _order(r["agent"] for r in rs):
            mine = [r for r in rs if r["agent"] == a]
            if mine[0]["steps"]:  # learned: training-episode success, mean and band (±1 sd) over seeds
                x = binned_curve(mine[0]["curve"], budget)[0]
                ys = np.array([binned_curve(r["curve"], budget)[1] for r in mine])
                with warnings.catch_warnings():  # a stretch in which no seed ended an episode stays NaN
                    warnings.simplefilter("ignore", RuntimeWarning)
                    m, sd = np.nanmean(ys, 0), np.nanstd(ys, 0)
                ax.plot(x, 100 * m, marker="o", ms=3, color=colors.get(a), label=f"{a} (n={len(mine)})")
                ax.fill_between(x, 100 * (m - sd), 100 * (m + sd), color=colors.get(a), alpha=0.15)
            else:  # a reference: its test-split success as a level line
                level = 100 * np.mean([r["eval_success_rate"] for r in mine])
                ax.axhline(level, ls="--", lw=1.2, color=colors.get(a), label=f"{a} (test)")
        ax.set_title(task)
        ax.set_xlabel("environment steps (subgoal decisions)")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("training-episode success (%)")
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def write_report(results: str | Path, out: str | Path | None = None) -> Path:
    runs = load_runs(results)
    if not runs:
        raise ValueError(f"no finished runs (*/*/seed*/summary.json) under {results}")
    out = Path(out or results)
    out.mkdir(parents=True, exist_ok=True)
    plot_curves(runs, out / "learning_curves.png")
    budgets = sorted({r["steps"] for r in runs if r["steps"]})
    eval_eps = sorted({r["eval_episodes"] for r in runs})
    text = [
        "# RL baselines at the subgoal level",
        "",
        f"{len(runs)} runs from `{results}`. Training budget: {', '.join(map(str, budgets)) or '–'} environment steps "
        f"(subgoal decisions) per run; each run is then measured on the first {', '.join(map(str, eval_eps))} "
        "test-split episodes with its deterministic policy. The references are executed directly on the same "
        "episodes: nomem (the memoryless composer's proposal), memory (MemoryWrapper's subgoal), oracle.",
        "",
        "## Final success on the test split (%)",
        "",
        "Mean ± sample sd over seeds of each run's success rate; in brackets the pooled count, its Wilson 95% "
        "interval and the number of seeds.",
        "",
        final_table(runs),
        "",
        "## Training throughput",
        "",
        throughput_table(runs),
        "",
        "## Learning curves",
        "",
        f"Success of the training episodes (train split) in {CURVE_BINS} equal stretches of the budget; line: "
        "mean over seeds, band: ± 1 sd; dashed: the references' test-split success.",
        "",
        "![learning_curves](learning_curves.png)",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(text))
    return path
