"""PixelComposer: the memoryless composer that sees only pixels, proprioception and the offered choices.

Most tests run on a numpy-drawn RoboMME observation (through RoboMMEAdapter.convert), with the
front camera of our tasks: an orange table plane, grey containers 6 cm tall, a grey button, cubes,
and the robot's grey hand hovering low over the table, gripper open, closed or holding.
"""

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from simplearm_gym.control.pixel_composer import (
    FAMILY_ACTIONS,
    GRIPPER_RANGE,
    HELD_OPENING_FRACTION,
    PixelComposer,
    holds_object,
    slot_kinds,
)
from simplearm_gym.memory.perception import Camera
from simplearm_gym.subgoal import parse_subgoal
from simplearm_gym.wrappers.robomme import RoboMMEAdapter, choice_verb

SRC = Path(__file__).resolve().parents[1] / "simplearm_gym" / "control" / "pixel_composer.py"
K = np.array([[128.0, 0, 128], [0, 128.0, 128], [0, 0, 1]])
#: our tasks' front camera: at (0.3, 0, 0.4), looking down the table at 63 degrees
E = np.array([[0.0, 1, 0, 0], [0.8944272, 0, -0.4472136, -0.0894427], [-0.4472136, 0, -0.8944272, 0.491935]])
CAMERA = Camera(K, E)
RAYS = CAMERA.rays((256, 256))
TABLE_RGB, GREY = (196, 108, 58), (150, 150, 150)
CHOICES = [
    {"label": "a", "action": "pick up the container", "need_parameter": True},
    {"label": "b", "action": "put down the container", "need_parameter": False},
    {"label": "c", "action": "press the button", "need_parameter": True},
]
#: the keys a pixel composer may read (wrist views, joints, info, oracle: none)
READABLE = {
    "front_rgb",
    "front_depth",
    "front_intrinsic",
    "front_extrinsic",
    "ee_pose",
    "gripper",
    "instruction",
    "available_choices",
}


def _on_plane(z):
    """Per pixel: the world point where its ray meets the plane at height z, and its depth."""
    d = (z - CAMERA.origin[2]) / RAYS[..., 2]
    return CAMERA.origin + d[..., None] * RAYS, d


def draw_scene(containers=((0.0, -0.12), (0.05, 0.12)), cubes=(), button=None, hand=(0.22, 0.0), noise_seed=0):
    """RGB and depth (metres) of the table with square containers (6 x 6 x 6 cm), cubes (colour,
    (x, y), 4 cm), a button (2 cm tall disc) and the robot's hand (a grey block, top 7 cm up, under
    the end effector).  Returns the images and each object's pixel mask."""
    rng = np.random.default_rng(noise_seed)
    rgb = np.empty((256, 256, 3), np.uint8)
    rgb[:] = TABLE_RGB
    rgb = np.clip(rgb + rng.integers(-6, 7, rgb.shape), 0, 255).astype(np.uint8)  # the wood's texture
    _, depth = _on_plane(0.0)
    masks = {}

    def paint(name, top, inside, color):
        pts, d = _on_plane(top)
        m = inside(pts) & (d < depth)
        rgb[m], depth[m] = color, d[m]
        masks[name] = m

    def square(cx, cy, half):
        return lambda p: (np.abs(p[..., 0] - cx) < half) & (np.abs(p[..., 1] - cy) < half)

    for i, (x, y) in enumerate(containers):
        paint(f"container_{i}", 0.06, square(x, y, 0.03), GREY)
    for color, (x, y) in cubes:
        paint(f"cube_{color}", 0.04, square(x, y, 0.02), {"red": (200, 20, 20), "blue": (20, 20, 200)}[color])
    if button is not None:
        bx, by = button
        paint("button", 0.02, lambda p: np.hypot(p[..., 0] - bx, p[..., 1] - by) < 0.025, (120, 120, 120))
    if hand is not None:
        paint("hand", 0.07, square(*hand, 0.03), (90, 90, 90))
    return rgb, depth[..., None].astype(np.float32), masks


def robomme_obs(
    rgb,
    depth,
    *,
    finger=0.04,
    hand=(0.22, 0.0),
    choices=CHOICES,
    instruction="pick up the container that hides the red cube",
):
    """Our observation of a RoboMME frame, through the adapter (depth in int16 mm, each finger's
    opening, the end effector as xyz + rpy); ``finger`` is each finger's opening."""
    frame = dict(
        front_rgb_list=[rgb],
        front_depth_list=[np.round(depth * 1000).astype(np.int16)],
        eef_state_list=[np.array([*hand, 0.07, np.pi, 0.0, 0.0])],
        gripper_state_list=[np.array([finger, finger])],
        front_camera_extrinsic_list=[E],
        wrist_rgb_list=[np.zeros_like(rgb)],
        joint_state_list=[np.zeros(7)],
    )
    info = {"task_goal": [instruction], "front_camera_intrinsic": K, "available_multi_choices": choices}
    adapter = RoboMMEAdapter()
    obs, _ = adapter.convert(frame, info, reset=True)
    return obs, adapter


class ReadOnlyTheObservation(dict):
    """An observation that raises on any key a pixel composer must not read, and on listing its keys."""

    def _check(self, key):
        if key not in READABLE and not str(key).startswith("subgoal"):
            raise AssertionError(f"the composer read obs[{key!r}]")

    def __getitem__(self, key):
        self._check(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self._check(key)
        return super().get(key, default)

    def __contains__(self, key):
        self._check(key)
        return super().__contains__(key)

    def _listing(self, *args, **kwargs):
        raise AssertionError("the composer listed the observation's keys")

    keys = values = items = __iter__ = copy = _listing


# ------------------------------------------------------------------------------------- (a) grounding
def test_proposals_are_admissible_grounded_on_the_drawn_containers_and_accepted_by_to_command():
    rgb, depth, masks = draw_scene()
    obs, adapter = robomme_obs(rgb, depth, finger=0.04)  # fully open: nothing held
    assert obs["gripper"][0] == pytest.approx(0.08)
    containers = masks["container_0"] | masks["container_1"]
    hit = set()
    for seed in range(12):
        sg = PixelComposer(seed)(obs)
        assert sg.text().startswith("pick up the container at <")  # the button is nowhere in view
        y, x = sg.point
        assert containers[y, x] and not masks["hand"][y, x]
        hit |= {name for name in ("container_0", "container_1") if masks[name][y, x]}
        command = adapter.to_command(sg)
        assert command == {"choice": "A", "point": [y, x]}
        assert adapter.to_command(sg.text()) == command  # the text the memory emits maps back too
        assert adapter.read_command(command) == sg
    assert hit == {"container_0", "container_1"}  # the draw reaches every candidate


def test_every_option_maps_back_to_its_own_choice():
    rgb, depth, _ = draw_scene(button=(-0.15, 0.0))
    choices = [
        {"label": "a", "action": "press the first button", "need_parameter": False},
        {"label": "b", "action": "press the second button", "need_parameter": False},
        {"label": "c", "action": "pick up the container", "need_parameter": True},
        {"label": "d", "action": "put down the container", "need_parameter": False},
        {"label": "e", "action": "remain static", "need_parameter": False},
    ]
    for finger in (0.0, 0.01, 0.04):
        obs, adapter = robomme_obs(rgb, depth, finger=finger, choices=choices)
        options = PixelComposer().options(obs)
        assert options
        for option in options:
            assert adapter.to_command(option.subgoal())["choice"] == option.choice["label"].upper()


def test_a_point_choice_is_grounded_on_the_kind_its_text_names():
    rgb, depth, masks = draw_scene(containers=((0.0, -0.12),), button=(-0.15, 0.05))
    obs, _ = robomme_obs(rgb, depth, finger=0.0)  # closed on nothing (after a press)
    options = PixelComposer().options(obs)
    by_action = {}
    for o in options:
        by_action.setdefault(o.choice["action"], []).append(o.points[0])
    assert set(by_action) == {"pick up the container", "press the button"}
    assert all(masks["button"][p] for p in by_action["press the button"])
    assert all(masks["container_0"][p] for p in by_action["pick up the container"])


def test_the_cube_choice_keeps_to_the_colour_the_instruction_names():
    rgb, depth, masks = draw_scene(containers=(), cubes=(("red", (0.0, -0.1)), ("blue", (0.05, 0.1))))
    choices = [
        {"label": "a", "action": "pick up the cube", "need_parameter": True},
        {"label": "b", "action": "put it into the bin", "need_parameter": False},
    ]
    obs, _ = robomme_obs(
        rgb, depth, finger=0.04, choices=choices, instruction="put two blue cubes into the bin, then press the button"
    )
    points = {PixelComposer(s)(obs).point for s in range(8)}
    assert points and all(masks["cube_blue"][p] for p in points)
    obs, _ = robomme_obs(rgb, depth, finger=0.04, choices=choices, instruction="pick up the same cube again")
    colours = {next(c for c in ("red", "blue") if masks[f"cube_{c}"][PixelComposer(s)(obs).point]) for s in range(12)}
    assert colours == {"red", "blue"}  # no colour named: any cube in view
    # the named colour out of view (the arm over it, say): no pick of another colour
    obs, _ = robomme_obs(
        rgb,
        depth,
        finger=0.04,
        choices=choices,
        instruction="watch the video, then put the green cube where it was placed right after the button was pressed",
    )
    assert not [o for o in PixelComposer(0).options(obs) if o.verb == "pick"]


def test_no_press_where_the_instruction_only_tells_of_the_videos_press():
    rgb, depth, _ = draw_scene(containers=(), cubes=(("red", (0.0, -0.1)),), button=(-0.15, 0.05))
    choices = [
        {"label": "a", "action": "pick up the cube", "need_parameter": True},
        {"label": "b", "action": "drop onto", "need_parameter": True},
        {"label": "c", "action": "press the button", "need_parameter": False},
    ]
    told = "watch the video, then put the red cube on the target it was placed on right before the button was pressed"
    asked = "pick up the red cube, place it on the target twice, then press the button to stop"
    for instruction, press in ((told, False), (asked, True)):
        obs, _ = robomme_obs(rgb, depth, finger=0.0, choices=choices, instruction=instruction)
        verbs = {o.verb for o in PixelComposer().options(obs)}
        assert "pick" in verbs and ("press" in verbs) == press, instruction


def test_a_drop_onto_choice_is_grounded_on_a_flat_target():
    rgb, depth, _ = draw_scene(containers=())
    pts, d = _on_plane(0.001)
    disc = np.hypot(pts[..., 0] - 0.05, pts[..., 1] + 0.05) < 0.04
    rgb[disc], depth[disc, 0] = (235, 235, 235), d[disc]
    choices = [
        {"label": "a", "action": "pick up the cube", "need_parameter": True},
        {"label": "b", "action": "drop onto", "need_parameter": True},
    ]
    obs, _ = robomme_obs(rgb, depth, finger=0.02, choices=choices)  # holding a 4 cm cube
    sg = PixelComposer()(obs)
    assert sg.verb == "place" and sg.phrase == "drop onto at <>" and disc[sg.point]


def test_slot_kinds_read_the_object_each_point_designates():
    assert slot_kinds("place the cube onto the target", "place", True) == ("target",)
    assert slot_kinds("move to the top of the button to prepare", "move_to", True) == ("button",)
    assert slot_kinds("pick up the peg by grasping one end", "pick", True) == ("peg",)
    assert slot_kinds("put it into the bin", "place", True) == ("fixture",)
    assert slot_kinds("drop onto", "place", True) == ("target",)
    assert slot_kinds("hook the cube at <> to the target at <> with the peg", "hook", True) == ("cube", "target")
    assert slot_kinds("put down the container", "put_down", False) == ()


# ------------------------------------------------------------------------------------- (b) holding
@pytest.mark.parametrize(
    "opening, held",
    [(0.0, False), (0.005, False), (0.02, True), (0.04, True), (0.07, True), (0.078, False), (0.08, False)],
)
def test_holding_is_read_from_the_opening_alone(opening, held):
    lo, hi = HELD_OPENING_FRACTION
    assert (lo * GRIPPER_RANGE, hi * GRIPPER_RANGE) == pytest.approx((0.01, 0.075))
    assert holds_object([opening]) is held


def test_holding_changes_the_admissible_set():
    rgb, depth, _ = draw_scene(button=(-0.15, 0.0))
    verbs = {}
    for finger in (0.0, 0.02, 0.04):  # closed on nothing, closed on a 4 cm object, open
        obs, _ = robomme_obs(rgb, depth, finger=finger)
        verbs[finger] = {o.verb for o in PixelComposer().options(obs)}
    assert verbs[0.0] == verbs[0.04] == {"pick", "press"}
    assert verbs[0.02] == {"put_down"}
    obs, _ = robomme_obs(rgb, depth, finger=0.02)
    assert PixelComposer(3)(obs).text() == "put down the container"


def test_nothing_admissible_falls_back_to_remain_static_else_the_first_choice():
    rgb, depth, _ = draw_scene(containers=())  # no container in view
    choices = CHOICES[:1] + [{"label": "b", "action": "remain static", "need_parameter": False}]
    obs, adapter = robomme_obs(rgb, depth, choices=choices)
    assert PixelComposer()(obs).text() == "remain static"
    obs, adapter = robomme_obs(rgb, depth, choices=CHOICES[:1])
    sg = PixelComposer()(obs)
    assert sg.verb == "pick" and sg.point_outside(256, 256) is None
    assert adapter.to_command(sg)["choice"] == "A"


def test_on_our_tasks_the_family_table_offers_the_actions():
    rgb, depth, masks = draw_scene()
    obs, _ = robomme_obs(rgb, depth, choices=None)
    assert obs["available_choices"] == ()
    sg = PixelComposer()(obs)  # the unmask family's actions: the containers are in view, no button
    assert sg.phrase == "pick up the container at <>" and (masks["container_0"] | masks["container_1"])[sg.point]
    for family, actions in FAMILY_ACTIONS.items():
        for a in actions:
            verb = choice_verb(a["action"])
            assert verb is not None, (family, a)
            n = len(slot_kinds(a["action"], verb, a["need_parameter"]))
            phrase = a["action"] + (" at <>" if a["need_parameter"] and "<>" not in a["action"] else "")
            assert parse_subgoal(phrase.replace("<>", "<1, 2>")).verb == verb
            assert (n > 0) == a["need_parameter"] == (verb in ("pick", "place", "press", "move_to", "hook", "push"))


# ------------------------------------------------------------------------------------- (c) purity
def test_the_same_observation_gives_the_same_proposal_and_the_composer_reads_only_the_observation():
    rgb, depth, _ = draw_scene(button=(-0.15, 0.0))
    obs, _ = robomme_obs(rgb, depth)
    assert "info" not in obs and "oracle" not in obs
    first = PixelComposer(7)(obs)
    strict = ReadOnlyTheObservation(obs)
    assert PixelComposer(7)(strict) == first  # a fresh composer, and only the allowed keys read
    assert PixelComposer(7)(ReadOnlyTheObservation(obs)) == PixelComposer(7)(dict(obs))
    with pytest.raises(AssertionError, match="wrist_rgb"):
        strict["wrist_rgb"]
    proposals = set()
    for k in range(12):  # another image (the same scene, the wood's texture redrawn) may give another
        rgb_k, depth_k, _ = draw_scene(button=(-0.15, 0.0), noise_seed=k)
        obs_k, _ = robomme_obs(rgb_k, depth_k)
        proposals.add(PixelComposer(7)(ReadOnlyTheObservation(obs_k)).text())
    assert len(proposals) > 1


def test_the_module_imports_no_simulator():
    tree = ast.parse(SRC.read_text())
    imported = {
        (n.module if isinstance(n, ast.ImportFrom) else a.name)
        for n in ast.walk(tree)
        if isinstance(n, (ast.Import, ast.ImportFrom))
        for a in n.names
    }
    assert imported <= {
        "__future__",
        "re",
        "zlib",
        "dataclasses",
        "typing",
        "numpy",
        "cv2",
        "subgoal",
        "memory.perception",
        "memory.spec",
        "wrappers.robomme",
    }, imported
    code = (
        "import sys, simplearm_gym.control.pixel_composer; "
        "print(sorted(m for m in ('sapien', 'mani_skill', 'torch', 'mplib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# ------------------------------------------------------------------------------------- (d) a real task
@pytest.mark.slow
def test_memory_over_the_pixel_composer_runs_a_val_episode_of_video_unmask():
    import gymnasium as gym

    from simplearm_gym import MemoryWrapper

    base = gym.make("SimpleARM/VideoUnmask-v0", composer=None, split="val")
    composer = PixelComposer(seed=0)
    env = MemoryWrapper(base, composer=composer)
    try:
        obs, info = env.reset(options={"episode": 0})
        done, steps = False, 0
        while not done:
            assert parse_subgoal(info["memory"]["proposal"]).verb in {o.verb for o in composer.options(obs)} | {"wait"}
            obs, _, term, trunc, info = env.step(obs["subgoal"])
            steps += 1
            done = term or trunc
        assert info["status"] in ("success", "fail", "timeout")
        assert steps <= base.unwrapped.max_decisions
    finally:
        env.close()
