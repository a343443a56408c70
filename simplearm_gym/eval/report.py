"""``simplearm report RESULTS.jsonl [...] --out DIR``: the paper's tables and figures from results files.

Writes ``DIR/report.md`` with

- the main table (suite, task, required state, one column per agent: success % with its Wilson 95%
  interval over every episode and seed; suite and overall averages of the task rates),
- the per-seed table (each agent's average success per policy seed, their mean and sample std),
- the episode-matched comparison (per suite: episodes only ``memory`` solved, only the baseline
  solved, and the paired difference with a paired-bootstrap 95% interval),
- the ablation-by-task matrix, with the cells whose mechanism the task's specification uses marked,

and the figures ``success_by_suite.png``, ``ablation_matrix.png`` and ``paired_differences.png``.
Rows of the real RoboMME benchmark (``"env": "robomme"``, from ``simplearm eval --env robomme``) get
their own section: the same success cells by task and suite for nomem / memory / oracle, and our mean
beside the paper's reported RoboMME means (:data:`PAPER_ROBOMME`), in a row of their own.
Several results files may be given; for an episode that appears twice the later file's row wins.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from .agents import ABLATIONS, MAIN_AGENTS
from .protocol import ResultsFile, row_key
from .stats import mean_std, paired_bootstrap, wilson

SUITE_ORDER = ("Counting", "Permanence", "Reference", "Imitation")
OURS = "memory"
PREDICTED = "\u25cf"  # marks an ablation cell whose mechanism the task's specification uses
#: The paper's reported RoboMME success (%, mean over its sixteen tasks), by our agent names:
#: SimpleARM (memory), no memory (nomem), oracle.  Theirs, not ours: shown beside our numbers only.
PAPER_ROBOMME = {"nomem": 32.70, "memory": 67.17, "oracle": 84.08}
PAPER_ROBOMME_NAMES = {"nomem": "no memory", "memory": "SimpleARM", "oracle": "oracle"}
ROBOMME_AGENT_ORDER = ("nomem", "memory", "oracle")


def is_robomme(row) -> bool:
    return row.get("env") == "robomme"


def load(paths) -> list[dict]:
    rows: dict[tuple, dict] = {}
    for p in paths:
        for r in ResultsFile(p).rows():
            rows[row_key(r)] = r
    return list(rows.values())


def agent_order(rows) -> list[str]:
    present = {r["agent"] for r in rows}
    known = [a for a in MAIN_AGENTS + ABLATIONS if a in present]
    return known + sorted(present - set(known))


def task_order(rows) -> list[str]:
    from ..envs.registration import SUITES

    present = {r["task"] for r in rows}
    ordered = [t for s in SUITE_ORDER for t in SUITES.get(s, ()) if t in present]
    return ordered + sorted(present - set(ordered))


def _by(rows, *keys):
    out = defaultdict(list)
    for r in rows:
        out[tuple(r[k] for k in keys)].append(r)
    return out


def _rate(rs) -> float:
    return sum(r["success"] for r in rs) / len(rs) if rs else float("nan")


def _pct(x) -> str:
    return "–" if x != x else f"{100 * x:.1f}"


def _cell(rs) -> str:
    if not rs:
        return "–"
    k, n = sum(r["success"] for r in rs), len(rs)
    lo, hi = wilson(k, n)
    return f"{100 * k / n:.1f} [{100 * lo:.0f}, {100 * hi:.0f}]"


def success_table(rows) -> str:
    """A compact task x agent table of successes (k/n and %)."""
    agents, tasks, cells = agent_order(rows), task_order(rows), _by(rows, "task", "agent")
    lines = ["| task | " + " | ".join(agents) + " |", "|---|" + "---|" * len(agents)]
    for t in tasks:
        parts = []
        for a in agents:
            rs = cells.get((t, a), [])
            errors = sum(r["status"] == "error" for r in rs)
            parts.append(
                (f"{sum(r['success'] for r in rs)}/{len(rs)}" + (f" ({errors} errors)" if errors else ""))
                if rs
                else "–"
            )
        lines.append(f"| {t} | " + " | ".join(parts) + " |")
    return "\n".join(lines)


def _task_memory(tasks) -> dict[str, str]:
    """Each task's own statement of the state it needs (its class's ``memory``), where importable."""
    try:
        from ..envs.registration import task_class

        return {t: task_class(t).memory for t in tasks}
    except Exception:  # noqa: BLE001 - the report also works without the simulator installed
        return {}


def main_table(rows, agents) -> str:
    tasks, cells = task_order(rows), _by(rows, "task", "agent")
    suite_of = {r["task"]: r.get("suite", "") for r in rows}
    required = {r["task"]: r.get("required_state", "") for r in rows}
    required.update({t: d for t, d in _task_memory(tasks).items() if d})
    head = "| suite | task | required state | " + " | ".join(agents) + " |"
    lines = [head, "|---|---|---|" + "---|" * len(agents)]
    suite_rates = defaultdict(lambda: defaultdict(list))
    for t in tasks:
        s = suite_of[t]
        lines.append(
            f"| {s} | {t} | {required[t]} | " + " | ".join(_cell(cells.get((t, a), [])) for a in agents) + " |"
        )
        for a in agents:
            if cells.get((t, a)):
                suite_rates[s][a].append(_rate(cells[(t, a)]))
    for s in [x for x in SUITE_ORDER if x in suite_rates] + sorted(set(suite_rates) - set(SUITE_ORDER)):
        lines.append(
            f"| **{s}** | *average* | | "
            + " | ".join(_pct(np.mean(suite_rates[s][a])) if suite_rates[s][a] else "–" for a in agents)
            + " |"
        )
    overall = []
    for a in agents:
        rates = [_rate(cells[(t, a)]) for t in tasks if cells.get((t, a))]
        overall.append(f"**{_pct(np.mean(rates))}**" if rates else "–")
    lines.append("| **all** | *average* | | " + " | ".join(overall) + " |")
    return "\n".join(lines)


def seed_table(rows, agents) -> str:
    """Each agent's mean task success per seed, and mean ± sd over the seeds that hold all of its
    tasks; a seed holding fewer is shown with how many and left out of the mean (not like for like)."""
    seeds = sorted({r["seed"] for r in rows})
    cells = _by(rows, "agent", "seed", "task")
    lines = [
        "| agent | " + " | ".join(f"seed {s}" for s in seeds) + " | mean ± sd |",
        "|---|" + "---|" * (len(seeds) + 1),
    ]
    for a in agents:
        tasks = {s: {t for (aa, ss, t) in cells if aa == a and ss == s} for s in seeds}
        n_all = len(set().union(*tasks.values()))
        per_seed, shown = [], []
        for s in seeds:
            rates = [_rate(cells[(a, s, t)]) for t in sorted(tasks[s])]
            x = float(np.mean(rates)) if rates else float("nan")
            full = len(tasks[s]) == n_all
            per_seed.append(x if full else float("nan"))
            shown.append(_pct(x) + ("" if full or not rates else f" ({len(tasks[s])}/{n_all} tasks)"))
        have = [x for x in per_seed if x == x]
        m, sd = mean_std(have) if have else (float("nan"), float("nan"))
        lines.append(f"| {a} | " + " | ".join(shown) + f" | {_pct(m)} ± {_pct(sd)} |")
    return "\n".join(lines)


def matched(rows, baseline: str, ours: str = OURS) -> dict:
    """Per suite (and ``all``): the episodes both agents ran, how many only ours or only the baseline
    solved, and the paired difference in success with its bootstrap interval."""
    by_key = {}
    for r in rows:
        by_key[(r["agent"], r["task"], r["seed"], r["split"], r["executor"], r["episode"], r.get("noise", "clean"))] = r
    pairs = defaultdict(list)
    for (agent, *rest), r in by_key.items():
        if agent != ours:
            continue
        other = by_key.get((baseline, *rest))
        if other is not None:
            pairs[r.get("suite", "")].append((r["success"], other["success"]))
            pairs["all"].append((r["success"], other["success"]))
    out = {}
    for suite, ps in pairs.items():
        a = np.array([p[0] for p in ps], dtype=float)
        b = np.array([p[1] for p in ps], dtype=float)
        diff, lo, hi = paired_bootstrap(a, b)
        out[suite] = dict(
            n=len(ps),
            ours_only=int(((a == 1) & (b == 0)).sum()),
            baseline_only=int(((a == 0) & (b == 1)).sum()),
            both=int(((a == 1) & (b == 1)).sum()),
            diff=diff,
            lo=lo,
            hi=hi,
        )
    return out


def matched_table(rows, agents, ours: str = OURS) -> str:
    lines = [
        f"| baseline | suite | paired episodes | only {ours} solved | only baseline solved | both | "
        f"{ours} − baseline (pp) [95% paired bootstrap] |",
        "|---|---|---|---|---|---|---|",
    ]
    for b in agents:
        if b == ours:
            continue
        m = matched(rows, b, ours)
        for s in [x for x in SUITE_ORDER if x in m] + (["all"] if "all" in m else []):
            v = m[s]
            lines.append(
                f"| {b} | {s} | {v['n']} | {v['ours_only']} | {v['baseline_only']} | {v['both']} | "
                f"{100 * v['diff']:+.1f} [{100 * v['lo']:+.1f}, {100 * v['hi']:+.1f}] |"
            )
    return "\n".join(lines)


def _predicted(rows) -> dict[str, set]:
    """Per task, the mechanisms the memory's specification uses (recorded with each memory row)."""
    out = defaultdict(set)
    for r in rows:
        if r["agent"] == OURS and r.get("mechanisms") is not None:
            out[r["task"]] |= set(r["mechanisms"])
    return out


def ablation_columns(rows) -> list[str]:
    present = {r["agent"] for r in rows}
    return [a for a in ABLATIONS if a in present]


def _matched_memory(cells, task: str, ablation_rows) -> list:
    """The memory's rows on the episodes the ablation ran (same seed and episode), so that a change
    is measured on the same episodes; all of the memory's rows where none match."""
    base = cells.get((task, OURS), [])
    keys = {(r["seed"], r["episode"], r.get("noise", "clean")) for r in ablation_rows}
    same = [r for r in base if (r["seed"], r["episode"], r.get("noise", "clean")) in keys]
    return same or base


def _is_predicted(ablation: str, mechanisms: set) -> bool:
    if ablation == "memory-always":
        return bool(mechanisms)  # reading memory for every proposal touches every task with state
    return ablation[len("memory-no-") :] in mechanisms


def ablation_table(rows) -> str:
    cols = ablation_columns(rows)
    if not cols:
        return "_no ablation results_"
    cells, pred = _by(rows, "task", "agent"), _predicted(rows)
    lines = [f"| task | {OURS} (same episodes) | " + " | ".join(cols) + " |", "|---|---|" + "---|" * len(cols)]
    for t in task_order(rows):
        if not any(cells.get((t, a)) for a in cols):
            continue
        ran = [r for a in cols for r in cells.get((t, a), [])]
        base = _matched_memory(cells, t, ran)
        parts = []
        for a in cols:
            rs = cells.get((t, a), [])
            mark = f" {PREDICTED}" if _is_predicted(a, pred.get(t, set())) else ""
            parts.append((f"{_pct(_rate(rs))} ({len(rs)})" if rs else "–") + mark)
        lines.append(f"| {t} | {_pct(_rate(base)) + f' ({len(base)})' if base else '–'} | " + " | ".join(parts) + " |")
    return "\n".join(lines)


def robomme_agents(rows) -> list[str]:
    present = {r["agent"] for r in rows}
    return [a for a in ROBOMME_AGENT_ORDER if a in present] + [
        a for a in agent_order(rows) if a not in ROBOMME_AGENT_ORDER
    ]


def robomme_table(rows, agents=None) -> str:
    """RoboMME rows: suite, task, one column per agent (success % [Wilson 95%]), suite means and the
    overall mean of the task rates; then our mean beside the paper's reported means, row by row."""
    rows = [r for r in rows if is_robomme(r)]
    agents = list(agents or robomme_agents(rows))
    tasks, cells = task_order(rows), _by(rows, "task", "agent")
    suite_of = {r["task"]: r.get("suite", "") for r in rows}
    lines = ["| suite | task | " + " | ".join(agents) + " |", "|---|---|" + "---|" * len(agents)]
    suite_rates = defaultdict(lambda: defaultdict(list))
    for t in tasks:
        s = suite_of[t]
        lines.append(f"| {s} | {t} | " + " | ".join(_cell(cells.get((t, a), [])) for a in agents) + " |")
        for a in agents:
            if cells.get((t, a)):
                suite_rates[s][a].append(_rate(cells[(t, a)]))
    for s in [x for x in SUITE_ORDER if x in suite_rates] + sorted(set(suite_rates) - set(SUITE_ORDER)):
        lines.append(
            f"| **{s}** | *average* | "
            + " | ".join(_pct(np.mean(suite_rates[s][a])) if suite_rates[s][a] else "–" for a in agents)
            + " |"
        )
    means, covered = {}, {}
    for a in agents:
        rates = [_rate(cells[(t, a)]) for t in tasks if cells.get((t, a))]
        means[a], covered[a] = (float(np.mean(rates)) if rates else float("nan")), len(rates)
    lines.append(
        "| **all** | *average* | " + " | ".join(f"**{_pct(means[a])}**" if covered[a] else "–" for a in agents) + " |"
    )
    splits = "/".join(sorted({r["split"] for r in rows}))
    head = (
        "| mean success (%) | "
        + " | ".join(
            a
            + (
                f" (paper: {PAPER_ROBOMME_NAMES[a]})"
                if a in PAPER_ROBOMME_NAMES and PAPER_ROBOMME_NAMES[a] != a
                else ""
            )
            for a in agents
        )
        + " |"
    )
    compare = [
        head,
        "|---|" + "---|" * len(agents),
        f"| ours, {splits} split (tasks covered) | "
        + " | ".join(f"{_pct(means[a])} ({covered[a]}/16)" if covered[a] else "–" for a in agents)
        + " |",
        "| the paper, reported (16 tasks; not ours) | "
        + " | ".join(f"{PAPER_ROBOMME[a]:.2f}" if a in PAPER_ROBOMME else "–" for a in agents)
        + " |",
    ]
    return "\n".join(lines) + "\n\n" + "\n".join(compare)


def robomme_section(rows) -> list[str]:
    rows = [r for r in rows if is_robomme(r)]
    agents = robomme_agents(rows)
    statuses = defaultdict(int)
    for r in rows:
        statuses[r.get("status", "?")] += 1
    seeds = sorted({r["seed"] for r in rows})
    text = [
        "## RoboMME (the real benchmark, multi_choice)",
        "",
        f"{len(rows)} episodes of RoboMME ({'/'.join(sorted({r['split'] for r in rows}))} split), policy seeds "
        f"{', '.join(map(str, seeds))} (the oracle has none: one run per episode); statuses: "
        + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items()))
        + ".  Success (%) with the Wilson 95% "
        "interval over a cell's episodes and seeds; averages are means of the task rates.  The last table "
        "puts our mean beside the paper's reported RoboMME means (SimpleARM 67.17, no memory 32.70, "
        "oracle 84.08), which are the paper's numbers, not results of this run.",
        "",
        robomme_table(rows, agents),
        "",
    ]
    if "memory" in agents and len(agents) > 1:
        text += [
            f"Episode-matched (same task, seed and episode) `{OURS}` against each baseline:",
            "",
            matched_table(rows, agents),
            "",
        ]
    text += ["Episodes per cell:", "", success_table(rows), ""]
    return text


# ---------------------------------------------------------------------------------------- figures
def _plt():
    try:
        import matplotlib
    except ImportError as e:  # the core install has no matplotlib: the tables need none, the figures do
        raise ModuleNotFoundError(
            "the report's figures need matplotlib: pip install 'simplearm-gym[report]' (or [sim])", name="matplotlib"
        ) from e

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_success_by_suite(rows, agents, path: Path) -> Path:
    plt = _plt()
    suites = [s for s in SUITE_ORDER if any(r.get("suite") == s for r in rows)] + ["all"]
    fig, ax = plt.subplots(figsize=(max(7, 1.3 * len(suites) * len(agents) / 3), 4))
    width = 0.8 / max(1, len(agents))
    for i, a in enumerate(agents):
        ys, los, his = [], [], []
        for s in suites:
            rs = [r for r in rows if r["agent"] == a and (s == "all" or r.get("suite") == s)]
            k, n = sum(r["success"] for r in rs), len(rs)
            lo, hi = wilson(k, n)
            y = k / n if n else float("nan")  # no bar where the agent has no episodes
            ys.append(100 * y)
            los.append(100 * max(0.0, y - lo) if n else 0.0)  # rounding can put a bound a hair past the rate
            his.append(100 * max(0.0, hi - y) if n else 0.0)
        x = np.arange(len(suites)) + (i - (len(agents) - 1) / 2) * width
        ax.bar(x, ys, width, yerr=[los, his], capsize=2, label=a)
    ax.set_xticks(np.arange(len(suites)), suites)
    ax.set_ylabel("success (%), Wilson 95% interval")
    ax.set_ylim(0, 105)
    ax.legend(ncol=min(len(agents), 8), fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.08), frameon=False)
    ax.set_title("Success by agent and suite (episodes pooled over tasks and seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def figure_ablation_matrix(rows, path: Path) -> Path | None:
    cols = ablation_columns(rows)
    if not cols:
        return None
    plt = _plt()
    cells, pred = _by(rows, "task", "agent"), _predicted(rows)
    tasks = [t for t in task_order(rows) if any(cells.get((t, a)) for a in cols)]
    drop = np.full((len(tasks), len(cols)), np.nan)
    for i, t in enumerate(tasks):
        for j, a in enumerate(cols):
            base = _matched_memory(cells, t, cells.get((t, a), []))
            if base and cells.get((t, a)):
                drop[i, j] = 100 * (_rate(cells[(t, a)]) - _rate(base))
    fig, ax = plt.subplots(figsize=(1.1 * len(cols) + 3, 0.38 * len(tasks) + 1.8))
    im = ax.imshow(drop, cmap="RdBu", vmin=-100, vmax=100, aspect="auto")
    for i, t in enumerate(tasks):
        for j, a in enumerate(cols):
            if drop[i, j] == drop[i, j]:
                mark = PREDICTED if _is_predicted(a, pred.get(t, set())) else ""
                ax.text(
                    j,
                    i,
                    f"{drop[i, j]:+.0f}{mark}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if abs(drop[i, j]) > 60 else "black",
                )
    ax.set_xticks(range(len(cols)), [c.replace("memory-", "") for c in cols], rotation=30, ha="right")
    ax.set_yticks(range(len(tasks)), tasks)
    fig.colorbar(im, ax=ax, label=f"success change vs {OURS} (pp)")
    ax.set_title(f"Ablations ({PREDICTED}: mechanism used by the task's specification)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def figure_paired_differences(rows, agents, path: Path) -> Path | None:
    baselines = [a for a in agents if a != OURS]
    data = {b: matched(rows, b) for b in baselines}
    data = {b: m for b, m in data.items() if m}
    if not data:
        return None
    plt = _plt()
    suites = [s for s in SUITE_ORDER if any(s in m for m in data.values())] + ["all"]
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(suites) * len(data) + 1.5))
    y, ticks, labels = 0.0, [], []
    for b, m in data.items():
        for s in suites:
            if s not in m:
                continue
            v = m[s]
            ax.errorbar(
                100 * v["diff"],
                y,
                xerr=[[100 * max(0.0, v["diff"] - v["lo"])], [100 * max(0.0, v["hi"] - v["diff"])]],
                fmt="o" if s != "all" else "D",
                color=f"C{list(data).index(b)}",
                capsize=3,
            )
            ticks.append(y)
            labels.append(f"{b} · {s}")
            y += 1
        y += 0.5  # a gap between baselines
    ax.set_yticks(ticks, labels, fontsize=7)
    ax.axvline(0, color="k", lw=0.8)
    ax.invert_yaxis()
    ax.set_xlabel(f"{OURS} − baseline success on the same episodes (pp), paired bootstrap 95%")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------- report
def write_report(paths, out_dir, *, command: str = "") -> Path:
    rows = load(paths)
    if not rows:
        raise ValueError(f"no results in {', '.join(map(str, paths))}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    robomme = [r for r in rows if is_robomme(r)]
    rows = [r for r in rows if not is_robomme(r)]
    if not rows:  # RoboMME's rows alone
        text = ["# SimpleARM evaluation report", ""]
        if command:
            text += ["Made with:", "", "```", command, "```", ""]
        path = out / "report.md"
        path.write_text("\n".join(text + robomme_section(robomme)))
        return path
    agents = [a for a in agent_order(rows) if a not in ABLATIONS]
    seeds = sorted({r["seed"] for r in rows})
    n_eps = len({(r["task"], r["episode"]) for r in rows})
    figs = [
        figure_success_by_suite(rows, agents, out / "success_by_suite.png"),
        figure_ablation_matrix(rows, out / "ablation_matrix.png"),
        figure_paired_differences(rows, agents, out / "paired_differences.png"),
    ]
    splits = sorted({r["split"] for r in rows})
    execs = sorted({r["executor"] for r in rows})
    text = [
        "# SimpleARM evaluation report",
        "",
        f"{len(rows)} episodes: {len(task_order(rows))} tasks, {len(agent_order(rows))} agents, policy seeds "
        f"{', '.join(map(str, seeds))}, {n_eps} task-episodes of the {'/'.join(splits)} split, "
        f"{'/'.join(execs)} executor.",
        "",
    ]
    if command:
        text += ["Made with:", "", "```", command, "```", ""]
    # the main table's cells (the ablation table gives its own counts)
    counts = {k: len(v) for k, v in _by(rows, "task", "agent").items() if k[1] in agents}
    tasks_of = {a: {t for (t, aa) in counts if aa == a} for a in agents}
    coverage = []
    if len(set(counts.values())) > 1:
        coverage.append(
            f"Cells hold {min(counts.values())} to {max(counts.values())} episodes (see the last table): "
            "the protocol is not complete, and a narrow cell's interval is wide."
        )
    if len({frozenset(v) for v in tasks_of.values()}) > 1:
        coverage.append("Not every agent has every task: an average covers the tasks that agent has.")
    text += [
        "## Main table",
        "",
        "Success (%) with the Wilson 95% interval over all episodes and seeds of a cell; averages are "
        "means of the task rates.",
        "",
        *([" ".join(coverage), ""] if coverage else []),
        main_table(rows, agents),
        "",
        "## Per seed",
        "",
        "Each agent's average task success for each policy seed; mean and sample "
        "standard deviation over the seeds that hold all of the agent's tasks (a seed marked k/N tasks "
        "holds fewer and is left out of it).",
        "",
        seed_table(rows, agents),
        "",
        "## Episode-matched comparison",
        "",
        f"Episodes run by both `{OURS}` and the baseline (same task, seed and episode).",
        "",
        matched_table(rows, agents),
        "",
        "## Ablations",
        "",
        f"Success (%) by task; {PREDICTED} marks a mechanism that the task's compiled specification uses "
        "(predicted to matter); the episodes in brackets.  A cell without it switches off a mechanism the "
        "specification does not use: that agent is the memory, computation for computation (tested), so "
        "`simplearm eval` runs it only where asked (`--run-unused-ablations`, here a few check episodes).",
        "",
        ablation_table(rows),
        "",
        "## Figures",
        "",
    ]
    text += [f"![{f.stem}]({f.name})" for f in figs if f is not None]
    text += ["", "## Episodes per cell", "", success_table(rows), ""]
    if robomme:
        text += robomme_section(robomme)
    path = out / "report.md"
    path.write_text("\n".join(text))
    return path


def load_manifest(path: str | Path) -> dict:
    """The tables of a results manifest (JSON: ``{table: {"about", "files", "report", "made_by"}}``:
    what it holds, its results files, its report's folder, how the results were made), with the files
    and the report folder resolved against the manifest's own folder."""
    path = Path(path)
    try:
        tables = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"cannot read the results manifest {path}: {e}") from e
    if not isinstance(tables, dict):
        raise ValueError(
            f"manifest {path}: expected an object of tables ({{name: {{...}}}}), got {type(tables).__name__}"
        )
    out = {}
    for name, t in tables.items():
        files = t.get("files") if isinstance(t, dict) else None
        if not (
            isinstance(files, list)
            and files
            and all(isinstance(f, str) for f in files)
            and isinstance(t.get("report"), str)
        ):
            raise ValueError(f"manifest {path}: table {name!r} needs 'files' (a list of paths) and 'report' (a folder)")
        out[name] = {**t, "files": [str(path.parent / f) for f in t["files"]], "report": str(path.parent / t["report"])}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="simplearm report", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("results", nargs="*", help="results files (JSON lines) from simplearm eval")
    ap.add_argument("--manifest", help="a results manifest (results/manifest.json): report its tables instead")
    ap.add_argument("--table", nargs="+", help="with --manifest, only these tables (default: all)")
    ap.add_argument("--out", help="folder for report.md and the figures (with --manifest: the table's own)")
    ap.add_argument("--command", default="", help="the command that made the results, quoted in the report")
    a = ap.parse_args(argv)
    if a.manifest and a.results:
        ap.error("give results files or --manifest, not both")
    if not (a.manifest or a.results):
        ap.error("give results files (JSON lines of simplearm eval) or --manifest results/manifest.json")
    try:
        if a.manifest:
            tables = load_manifest(a.manifest)
            wanted = a.table or list(tables)
            unknown = [t for t in wanted if t not in tables]
            if unknown:
                raise ValueError(f"no table {', '.join(unknown)} in {a.manifest}; it has: {', '.join(tables)}")
            if a.out and len(wanted) > 1:
                raise ValueError("--out takes one table (--table NAME)")
            jobs = [
                (tables[t]["files"], a.out or tables[t]["report"], a.command or tables[t].get("made_by", ""))
                for t in wanted
            ]
        else:
            if not a.out:
                ap.error("--out is required with results files")
            jobs = [(a.results, a.out, a.command)]
        for files, out, command in jobs:
            missing = [p for p in files if not Path(p).exists()]
            if missing:
                raise SystemExit(f"simplearm report: no such results file: {', '.join(missing)}")
            print(f"wrote {write_report(files, out, command=command)}")
    except ValueError as e:
        raise SystemExit(f"simplearm report: {e}") from e
    return 0


if __name__ == "__main__":
    sys.exit(main())
