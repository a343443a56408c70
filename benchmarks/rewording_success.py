"""Memory success with reworded instructions against the canonical one, episode by episode.

    .venv/bin/python benchmarks/rewording_success.py --tasks all --episodes 20 --half test \\
        --split val --workers 2 --out results/rewordings/success_test.jsonl
    .venv/bin/python benchmarks/rewording_success.py --summary results/rewordings/success_test.jsonl

Each episode of the split is run twice by the memory agent (``MemoryWrapper`` over the pixel-free
composer of the protocol's ``memory`` agent, fast executor): once with the task's own instruction and
once with a rewording from ``rewordings.jsonl`` (of the chosen half), given to the task with
``reset(options={"instruction": ...})``.  The rewording is filled with the episode's own values
(colours, counts, ordinals), read back from the canonical instruction by matching it against the
task's canonical templates (:data:`rewording_accuracy.CANONICAL`), and chosen among the rewordings
whose conditions those values meet, in turn by episode.  Rows are appended as they finish; a file
that exists is resumed: a finished (task, episode, variant) is not rerun while the compiler still
compiles its instruction to the specification recorded in the row (a rerun row replaces it).  The summary prints
success per task and per suite for both variants.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import re
import sys
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import rewording_accuracy as ra  # noqa: E402

_NUMBER = {"word": ra.WORDS, "ordinal": ra.ORDINALS}


def _template_regex(template: str) -> tuple[re.Pattern, list[tuple[str, str]]]:
    """A regular expression for a canonical template, and its (slot, format) groups in order."""
    slots, parts, pos = [], [], 0
    for m in re.finditer(r"\{(\w+)(?::(\w+))?\}", template):
        parts.append(re.escape(template[pos : m.start()]))
        name, spec = m.group(1), m.group(2) or ""
        if name == "cubes":
            parts.append(r"(.+?)")
        elif spec in ("word", "ordinal", "times"):
            parts.append(r"(\w+(?: times)?)")
        else:
            parts.append(r"(\w+)")
        slots.append((name, spec))
        pos = m.end()
    parts.append(re.escape(template[pos:]))
    return re.compile("".join(parts) + r"\Z"), slots


def _number(text: str, spec: str) -> int:
    text = text.replace(" times", "")
    if spec == "times" and text in ("once", "twice"):
        return {"once": 1, "twice": 2}[text]
    for table in (ra.WORDS, ra.ORDINALS):
        if text in table:
            return table.index(text)
    return int(re.sub(r"\D", "", text))


def slot_values(task: str, instruction: str) -> dict | None:
    """The values (colour, n, k, picks, cubes, ...) that the task's canonical template was filled with."""
    templates = [(cond, t) for cond, t in ra.CANONICAL[task].items()]
    templates += [(cond, t) for cond, ts in ra.ALTERNATES.get(task, {}).items() for t in ts]
    for cond, template in templates:
        rx, slots = _template_regex(template)
        m = rx.match(instruction)
        if not m:
            continue
        values = dict(ra.VALUE_SETS[0])
        for (name, spec), text in zip(slots, m.groups()):
            if name == "cubes":
                values[name] = tuple(
                    (c, _number(n, "word")) for n, c in re.findall(r"(\w+) (red|green|blue) cubes?", text)
                )
            elif name in ("n", "k"):
                values[name] = _number(text, spec)
            else:
                values[name] = text
        if cond:  # the condition the template was chosen under is a value too
            key, want = cond
            values[key] = 1 if (key, want) == ("n", "1") else values["n"] if key == "n" else want
        return values
    return None


def choose_rewording(task: str, values: dict, half: str, episode: int, entries: list[dict]) -> dict | None:
    pool = [e for e in entries if e["task"] == task and e["half"] == half and ra._applies(e["applies"], values)]
    return pool[episode % len(pool)] if pool else None


def _compiled(text: str) -> dict:
    from simplearm_gym.memory.spec import compile_instruction

    return json.loads(json.dumps(compile_instruction(text).to_dict()))  # as a row holds it (lists, not tuples)


def _comparable(spec: dict | None) -> dict | None:
    """A compiled specification without the fields that never changed what the memory does: the
    former ``readers`` (consulted by no module) and a counter's default ``target_source``."""
    if spec is None:
        return None
    spec = {k: v for k, v in spec.items() if k != "readers"}
    spec["counters"] = [
        {k: v for k, v in c.items() if (k, v) != ("target_source", "instruction")} for c in spec.get("counters", [])
    ]
    return spec


def _still_valid(row: dict) -> bool:
    """A finished row counts as done while the compiler still reads its instruction the same way."""
    text = row.get("instruction") or row.get("canonical")
    return (
        row.get("status") != "error"
        and text is not None
        and _comparable(row.get("compiled")) == _comparable(_compiled(text))
    )


def run_one(job: tuple) -> dict:
    task, episode, variant, half, split = job
    from simplearm_gym.eval.agents import make_base_env, parse_agent, wrap_agent

    t0 = time.time()
    spec = parse_agent("memory")
    env = wrap_agent(make_base_env(task, spec, executor="fast", split=split), spec)
    row = dict(task=task, episode=episode, variant=variant, half=half, split=split)
    try:
        obs, info = env.reset(options={"episode": episode})
        canonical = str(obs["instruction"])
        row["canonical"] = canonical
        if variant == "reworded":
            values = slot_values(task, canonical)
            if values is None:
                raise ValueError(f"the canonical instruction {canonical!r} matches none of {task}'s templates")
            entry = choose_rewording(task, values, half, episode, ra.load())
            text = ra.SlotFormatter().format(entry["template"], **values)
            row.update(rewording=entry["id"], instruction=text)
            obs, info = env.reset(options={"episode": episode, "instruction": text})
        row["spec"] = info["memory"]["spec"]
        row["compiled"] = _compiled(str(obs["instruction"]))
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(obs["subgoal"])
            done = terminated or truncated
        row.update(status=info["status"], success=info["status"] == "success", decisions=info["decisions"])
    except Exception as e:  # noqa: BLE001 - a broken episode is a failed row, not a lost run
        row.update(status="error", success=False, error=f"{type(e).__name__}: {e}")
    finally:
        env.close()
    row["seconds"] = round(time.time() - t0, 2)
    return row


def summary(path: Path) -> dict:
    from simplearm_gym.eval.protocol import suite_of

    latest = {}
    for line in path.open():
        if line.strip():
            r = json.loads(line)
            latest[(r["task"], r["episode"], r["variant"])] = r  # a rerun row replaces the earlier one
    rows = list(latest.values())
    cells: dict = defaultdict(lambda: [0, 0])
    for r in rows:
        # a task beyond the benchmark's sixteen is in suite "extra", and not in "all"
        for key in (r["task"], suite_of(r["task"])) + (("all",) if suite_of(r["task"]) != "extra" else ()):
            cells[(key, r["variant"])][0] += bool(r["success"])
            cells[(key, r["variant"])][1] += 1
    keys = list(dict.fromkeys([r["task"] for r in rows])) + sorted({suite_of(r["task"]) for r in rows}) + ["all"]
    print("| task / suite | canonical | reworded | difference (points) |\n|---|---|---|---|")
    for k in keys:
        (a, n), (b, m) = cells[(k, "canonical")], cells[(k, "reworded")]
        diff = (100 * b / m - 100 * a / n) if n and m else float("nan")
        print(f"| {k} | {a}/{n} | {b}/{m} | {diff:+.1f} |")
    not_understood = sum(1 for r in rows if r["variant"] == "reworded" and not (r.get("spec") or {}).get("understood"))
    print(f"reworded episodes whose instruction was not understood: {not_understood}")
    return dict(cells)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tasks", nargs="+", default=["all"])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--first-episode", type=int, default=0)
    ap.add_argument("--half", choices=("dev", "test"), default="test")
    ap.add_argument("--split", choices=("train", "val", "test"), default="val")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--summary", type=Path, help="print the table of a results file and stop")
    a = ap.parse_args(argv)
    if a.summary:
        return summary(a.summary)
    if a.out is None:
        ap.error("--out is required to run")
    from simplearm_gym.eval.protocol import expand_tasks

    done = set()
    if a.out.exists():
        done = {(r["task"], r["episode"], r["variant"]) for r in map(json.loads, a.out.open()) if _still_valid(r)}
    jobs = [
        (t, ep, v, a.half, a.split)
        for ep in range(a.first_episode, a.first_episode + a.episodes)
        for t in expand_tasks(a.tasks)
        for v in ("canonical", "reworded")
        if (t, ep, v) not in done
    ]
    a.out.parent.mkdir(parents=True, exist_ok=True)
    print(f"{len(jobs)} episodes to run ({len(done)} done)", flush=True)
    with a.out.open("a") as f, mp.get_context("spawn").Pool(a.workers, maxtasksperchild=8) as pool:
        for row in pool.imap_unordered(run_one, jobs):
            f.write(json.dumps(row) + "\n")
            f.flush()
            print(row["task"], row["episode"], row["variant"], row["status"], row["seconds"], flush=True)
    return summary(a.out)


if __name__ == "__main__":
    main()
