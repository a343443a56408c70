"""``simplearm record``: an episode as an mp4 with the memory's view drawn on its frames.

    simplearm record --task ButtonUnmaskSwap --episode 3 --agent memory --out results/videos

Each video frame shows the front view (enlarged), the wrist view, a state panel and a caption lane:

- demonstration frames have an amber border and a "demonstration" tag;
- at each decision (held for a moment) the composer's proposed point is a red ring and the memory's
  rewritten point a green ring, joined by an arrow when they differ;
- what the memory binds and recalls is drawn where it is: containers bound to a hidden colour as
  boxes labelled with that colour, marked, handled and placed-on objects, a grasped peg end;
- where counted events happened (presses, visits, placements) are numbered dots;
- the state panel gives the current count, route index or binding, and the caption lane the proposal,
  what the memory did (rewrote, confirmed, abstained) and the subgoal being executed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from ..memory.perception import Camera
from ..subgoal import parse_subgoal

SCALE = 2  # the front view is drawn at twice its resolution
LANE = 80  # 512 + 80 is a multiple of 16, as video codecs want
PANEL_W = 256
HOLD = 12  # video frames a decision stays on screen
AMBER, RED, GREEN, CYAN, WHITE, YELLOW = (
    (255, 176, 0),
    (230, 40, 40),
    (40, 220, 80),
    (0, 200, 255),
    (245, 245, 245),
    (255, 235, 60),
)
COLOR_RGB = {"red": (230, 40, 40), "green": (40, 200, 60), "blue": (60, 110, 255)}


def _text(img, text, org, color=WHITE, scale=0.42, thick=1):
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), thick + 2, cv2.LINE_AA)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, color, thick, cv2.LINE_AA)


def _wrap(text: str, width: int) -> list[str]:
    words, lines, cur = text.split(), [], ""
    for w in words:
        if len(cur) + len(w) + 1 > width and cur:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}".strip()
    return lines + ([cur] if cur else [])


def memory_entities(state: dict) -> list[tuple[str, tuple, tuple]]:
    """(label, world xyz, colour) of what the memory's state places in the scene."""
    out = []
    tracks = {str(k): v for k, v in (state.get("tracks") or {}).items()}
    for color, track in (state.get("binding") or {}).items():
        if track is not None and str(track) in tracks:
            xy = tracks[str(track)]
            out.append((f"{color} under", (xy[0], xy[1], 0.04), COLOR_RGB.get(color, CYAN)))
    for m in state.get("marks") or []:
        out.append(
            ("marked" + (" (done)" if m.get("picked") else ""), (*m["xy"], 0.02), COLOR_RGB.get(m.get("color"), CYAN))
        )
    if state.get("handled_xy") is not None:
        out.append(("handled in video", (*state["handled_xy"], 0.02), CYAN))
    for i, xy in enumerate(state.get("sequence_xy") or []):
        out.append((f"placed #{i + 1}", (*xy, 0.0), YELLOW))
    if state.get("answer_xy") is not None:
        out.append(("answer", (*state["answer_xy"], 0.0), GREEN))
    if state.get("grasped_end_xy") is not None:
        out.append(("grasped end", (*state["grasped_end_xy"], 0.01), CYAN))
    return out


def state_lines(state: dict) -> list[str]:
    """The state panel: counts, routes, bindings, manners, in short lines."""
    lines = []
    for key, label in (
        ("buttons_pressed", "presses"),
        ("swings", "swings"),
        ("placements", "placements"),
        ("visits", "visits"),
        ("repicks", "re-picks"),
        ("marks_picked", "marked picked"),
    ):
        if key in state and not isinstance(state[key], list):
            tgt = state.get("target")
            lines.append(f"{label}: {state[key]}" + (f" / {tgt}" if tgt is not None and key != "marks_picked" else ""))
    if "shown_count" in state:
        n = "?" if state["shown_count"] is None else state["shown_count"]
        lines.append(f"discs shown: {n}" + (" (final)" if state.get("shown_phase") == "over" else ""))
    if "tally" in state:
        lines.append(
            "bin: " + ", ".join(f"{c} {n}/{state.get('quota', {}).get(c, '?')}" for c, n in state["tally"].items())
        )
    if state.get("route"):
        at = state.get("route_index", 0)
        lines.append(f"route: {at} of {len(state['route'])} steps done")
        lines += [
            f"{'>' if i == at else ' '} {i + 1}. {str(m).replace('route_', '')}" for i, m in enumerate(state["route"])
        ]
    if state.get("binding"):
        lines.append(
            "bound: " + ", ".join(f"{c}->{'?' if t is None else '#' + str(t)}" for c, t in state["binding"].items())
        )
        lines.append(f"containers lifted: {state.get('picks_done', 0)}")
    if state.get("manner"):
        lines.append(f"manner: {state['manner']}")
    if state.get("insertion_side"):
        lines.append(f"insert from: {state['insertion_side']}")
    if state.get("press_after"):
        lines.append(f"press after placement {state['press_after']}")
    return lines


def _operation(record: dict) -> str:
    if not record:
        return "no memory"
    if record.get("note"):
        return record["note"]
    if not record.get("read"):
        return "not read (the proposal does not depend on history)"
    if record.get("rewritten"):
        return f"REWROTE -> {record['subgoal']}"
    if record.get("abstained"):
        return f"abstained ({', '.join(record['abstained'])}): proposal kept"
    return "read: proposal confirmed"


class Overlay:
    """Draws one video frame: the views, the memory's entities and events, the panel and the lane."""

    def __init__(self, obs: dict):
        self.camera = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
        self.instruction = str(obs["instruction"])

    def _px(self, world) -> tuple[int, int] | None:
        p = self.camera.project(world)
        return None if p is None else (int(p[1] * SCALE), int(p[0] * SCALE))  # (x, y) for OpenCV

    def draw(
        self,
        frame: dict,
        *,
        state: dict,
        events: list,
        caption: list[str],
        decision: dict | None = None,
        agent: str = "",
    ) -> np.ndarray:
        front = cv2.resize(
            np.ascontiguousarray(frame["front_rgb"]), None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST
        )
        H, W = front.shape[:2]
        for label, xyz, color in memory_entities(state):
            p = self._px(xyz)
            if p is None:
                continue
            cv2.rectangle(front, (p[0] - 22, p[1] - 22), (p[0] + 22, p[1] + 22), color, 2)
            _text(front, label, (p[0] - 22, p[1] - 26), color, 0.4)
        for i, (label, xyz) in enumerate(events):
            p = self._px(xyz)
            if p is not None:
                cv2.circle(front, p, 6, YELLOW, -1)
                _text(front, f"{i + 1}", (p[0] + 7, p[1] + 4), YELLOW, 0.4)
        if decision:
            prop, final = decision.get("proposal"), decision.get("subgoal")
            pp = prop.points[0] if prop is not None and prop.points else None
            fp = final.points[0] if final is not None and final.points else None
            if pp is not None:
                cv2.circle(front, (pp[1] * SCALE, pp[0] * SCALE), 14, RED, 3)
                _text(front, "proposed", (pp[1] * SCALE + 16, pp[0] * SCALE - 10), RED)
            if fp is not None and fp != pp:
                if pp is not None:
                    cv2.arrowedLine(
                        front, (pp[1] * SCALE, pp[0] * SCALE), (fp[1] * SCALE, fp[0] * SCALE), GREEN, 2, tipLength=0.08
                    )
                cv2.circle(front, (fp[1] * SCALE, fp[0] * SCALE), 14, GREEN, 3)
                _text(front, "memory", (fp[1] * SCALE + 16, fp[0] * SCALE + 18), GREEN)
        if frame.get("demonstration"):
            cv2.rectangle(front, (0, 0), (W - 1, H - 1), AMBER, 8)
            _text(front, "DEMONSTRATION", (14, 28), AMBER, 0.7, 2)
        _text(front, f"t={frame.get('elapsed_steps', '')}", (W - 80, H - 12))
        wrist = np.ascontiguousarray(frame.get("wrist_rgb", np.zeros_like(frame["front_rgb"])))
        panel = np.full((H - wrist.shape[0], PANEL_W, 3), 24, np.uint8)
        _text(panel, f"agent: {agent}", (8, 20), CYAN)
        for i, line in enumerate(state_lines(state)[:13]):
            _text(panel, line[:38], (8, 42 + 18 * i))
        side = np.concatenate([cv2.resize(wrist, (PANEL_W, wrist.shape[0] * PANEL_W // wrist.shape[1])), panel], 0)[:H]
        if side.shape[0] < H:
            side = np.concatenate([side, np.full((H - side.shape[0], PANEL_W, 3), 24, np.uint8)], 0)
        top = np.concatenate([front, side], 1)
        lane = np.full((LANE, top.shape[1], 3), 12, np.uint8)
        for i, line in enumerate(caption[:3]):
            _text(lane, line[:110], (8, 18 + 20 * i), WHITE if i else CYAN)
        return np.concatenate([top, lane], 0)


def _events_from_trace(trace: list[dict]) -> list[tuple[str, tuple]]:
    """Where counted events were written (progress records with a place)."""
    out = []
    for ev in trace:
        if ev.get("op") == "write" and ev.get("store") == "progress" and ev.get("value") is not None:
            v = ev["value"]
            if isinstance(v, (list, tuple)) and len(v) >= 2 and all(isinstance(x, (int, float)) for x in v[:2]):
                out.append((str(ev.get("counter", "")), (float(v[0]), float(v[1]), 0.02)))
    return out


def record_episode(
    task: str,
    *,
    agent: str = "memory",
    episode: int = 3,
    split: str = "test",
    seed: int = 7,
    executor: str = "fast",
    out: str | Path = "results/videos",
    fps: int = 10,
) -> tuple[Path, dict]:
    """Run one episode of ``agent`` and write it as an mp4 with the overlay; returns the path and the
    episode's outcome (status, decisions, rewrites)."""
    import imageio.v2 as imageio

    from .agents import make_agent_env, parse_agent

    spec = parse_agent(agent)
    env = make_agent_env(task, spec, executor=executor, split=split, seed=seed, record_frames=True)
    obs, info = env.reset(options={"episode": episode})
    overlay = Overlay(obs)
    path = Path(out) / f"{task}_{split}{episode}_{agent}_s{seed}.mp4"
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=16)
    trace: list[dict] = []
    state: dict = {}
    rewrites = 0

    def decision_record(obs, info):
        rec = info.get("memory") or {}
        proposal = parse_subgoal(rec["proposal"]) if rec.get("proposal") else parse_subgoal(str(obs["subgoal"]))
        return rec, proposal, parse_subgoal(str(obs["subgoal"]))

    def put(img):
        writer.append_data(img)

    try:
        frames = list(info["frames"])
        header = f"{task} ({split} {episode}, seed {seed}): {overlay.instruction}"
        for f in frames[:-1]:
            put(
                overlay.draw(
                    f,
                    state=state,
                    events=[],
                    agent=agent,
                    caption=_wrap(header, 100)[:2] + ["demonstration" if f.get("demonstration") else "start"],
                )
            )
        done, k = False, 0
        while not done:
            rec, proposal, final = decision_record(obs, info)
            trace += rec.get("trace", [])
            events = _events_from_trace(trace)  # once per decision, not per video frame
            state = rec.get("state") or state
            rewrites += bool(rec.get("rewritten"))
            caption = [
                f"decision {k + 1}: proposal: {proposal.text()}",
                f"memory: {_operation(rec) if spec.uses_memory else 'none (' + agent + ')'}",
                f"executing: {final.text()}",
            ]
            still = overlay.draw(
                frames[-1] if frames else obs,
                state=state,
                events=events,
                caption=caption,
                decision={"proposal": proposal, "subgoal": final},
                agent=agent,
            )
            for _ in range(HOLD):
                put(still)
            obs, _, terminated, truncated, info = env.step(obs["subgoal"])
            frames = list(info["frames"])
            run_caption = [
                f"decision {k + 1}: executing: {final.text()}",
                f"memory: {_operation(rec) if spec.uses_memory else 'none'}",
                f"status: {info['status']}",
            ]
            for f in frames:
                put(overlay.draw(f, state=state, events=events, caption=run_caption, agent=agent))
            done = terminated or truncated
            k += 1
        end = overlay.draw(
            frames[-1] if frames else obs,
            state=state,
            events=events,
            agent=agent,
            caption=[
                f"episode over: {info['status'].upper()} after {info['decisions']} decisions",
                f"memory rewrote {rewrites} proposals" if spec.uses_memory else agent,
                "",
            ],
        )
        for _ in range(HOLD * 2):
            put(end)
    finally:
        writer.close()
        env.close()
    return path, {"status": info["status"], "decisions": info["decisions"], "rewrites": rewrites}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="simplearm record", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--task", default="ButtonUnmaskSwap")
    ap.add_argument("--episode", type=int, default=3)
    ap.add_argument(
        "--agent", default="memory", help="any agent of simplearm eval (memory, nomem, recent16, oracle, ...)"
    )
    ap.add_argument("--split", default="test", choices=["train", "val", "test"])
    ap.add_argument("--seed", type=int, default=7, help="policy seed")
    ap.add_argument("--executor", default="fast", choices=["fast", "motion_planning"])
    ap.add_argument("--fps", type=int, default=10)
    ap.add_argument("--out", default="results/videos", help="folder for the mp4")
    a = ap.parse_args(argv)
    try:
        path, outcome = record_episode(
            a.task,
            agent=a.agent,
            episode=a.episode,
            split=a.split,
            seed=a.seed,
            executor=a.executor,
            out=a.out,
            fps=a.fps,
        )
    except ValueError as e:
        raise SystemExit(f"simplearm record: {e}") from e
    print(f"{path}: {outcome['status']} after {outcome['decisions']} decisions, {outcome['rewrites']} rewrites")
    return 0


if __name__ == "__main__":
    sys.exit(main())
