"""The RoboMME adapter: MemoryWrapper on the real benchmark's list-valued format.

RoboMME itself is not installed here (it needs gymnasium 0.29), so these tests build observations in
its format from one of our episodes, served by a minimal environment that uses no gymnasium 1.x
behaviour: plain ``reset``/``step`` methods and two space attributes.
"""

import numpy as np
import pytest

from simplearm_gym.subgoal import Subgoal, parse_subgoal
from simplearm_gym.wrappers.memory import MemoryWrapper
from simplearm_gym.wrappers.robomme import RoboMMEAdapter, rpy_to_quat_wxyz


def quat_to_rpy(q):
    w, x, y, z = q
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def to_robomme(frames, current_obs):
    """Our frames (the last one being the current view) in RoboMME's list-valued observation."""

    def depth_mm(d):
        return np.round(np.asarray(d) * 1000).astype(np.int16)

    return {
        "front_rgb_list": [f["front_rgb"] for f in frames],
        "wrist_rgb_list": [f["wrist_rgb"] for f in frames],
        "front_depth_list": [depth_mm(f["front_depth"]) for f in frames],
        "wrist_depth_list": [depth_mm(f["wrist_depth"]) for f in frames],
        "eef_state_list": [np.concatenate([f["ee_pose"][:3], quat_to_rpy(f["ee_pose"][3:])]) for f in frames],
        "joint_state_list": [f["joint_pos"] for f in frames],
        "gripper_state_list": [np.repeat(np.asarray(f["gripper"]).reshape(-1)[:1] / 2, 2) for f in frames],
        "front_camera_extrinsic_list": [current_obs["front_extrinsic"] for _ in frames],
        "wrist_camera_extrinsic_list": [f["wrist_extrinsic"] for f in frames],
    }


class Secret:
    """RoboMME's oracle text: any use of it (str, compare, format, attribute) fails the test."""

    def __getattr__(self, name):
        raise AssertionError(f"the oracle's subgoal text was used ({name})")

    def __str__(self):
        raise AssertionError("the oracle's subgoal text was read")

    __repr__ = __str__

    def __eq__(self, other):
        raise AssertionError("the oracle's subgoal text was compared")

    __hash__ = object.__hash__


SECRET = Secret()


class RecordedRoboMME:
    """Serves a recorded episode of ours in RoboMME's format, whatever action it is given."""

    observation_space = None
    action_space = None
    metadata = {}
    render_mode = None
    spec = None

    def __init__(self, episode, instruction):
        self.episode, self.instruction, self.k = episode, instruction, 0

    def _emit(self, step, reset):
        frames = [f for f in step["frames"] if not (not reset and f.get("demonstration"))]
        cur = {
            k: step["obs"][k]
            for k in (
                "front_rgb",
                "front_depth",
                "wrist_rgb",
                "wrist_depth",
                "ee_pose",
                "joint_pos",
                "gripper",
                "wrist_extrinsic",
            )
        }
        obs = to_robomme(frames + [cur], step["obs"])
        info = {
            "task_goal": [self.instruction, "another phrasing"],
            "status": "ongoing",
            "front_camera_intrinsic": step["obs"]["front_intrinsic"],
            "simple_subgoal_online": SECRET,
            "grounded_subgoal_online": SECRET,
        }
        return obs, info

    def reset(self, seed=None, options=None):
        self.k = 0
        return self._emit(self.episode[0], True)

    def step(self, action):
        self.k += 1
        obs, info = self._emit(self.episode[self.k], False)
        return obs, 0.0, self.k == len(self.episode) - 1, False, info

    def close(self):
        pass


@pytest.fixture(scope="module")
def native_run():
    import gymnasium as gym

    import simplearm_gym  # noqa: F401

    env = MemoryWrapper(gym.make("SimpleARM/PatternLock-v0", composer="current_view"), record_episode=True)
    obs, info = env.reset(options={"episode": 2})
    rewritten = [obs["subgoal"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(obs["subgoal"])
        rewritten.append(obs["subgoal"])
        done = term or trunc
    return env.episode, rewritten, info["status"]


@pytest.mark.sim
def test_memory_on_robomme_format_makes_the_native_decisions(native_run):
    episode, rewritten, status = native_run
    assert status == "success"
    proposals = iter([s["proposal"] for s in episode])
    seen = []

    def user_composer(obs):  # a user's composer: sees only the (adapted) observation
        seen.append(obs)
        return next(proposals)

    fake = RecordedRoboMME(episode, episode[0]["obs"]["instruction"])
    env = MemoryWrapper(fake, adapter="robomme", composer=user_composer)
    obs, info = env.reset()
    out = [obs["subgoal"]]
    done = False
    while not done:
        obs, _, term, trunc, info = env.step({"choice": "a", "point": list(obs["subgoal_point"])})
        out.append(obs["subgoal"])
        done = term or trunc
    assert out == rewritten
    assert env.memory.state()["route"] and env.memory.spec.family == "grid_route"
    # RoboMME's oracle text was never used by the adapter, the memory or the composer (Secret raises
    # on any use); it stays in the info, untouched, where evaluation reads it
    from simplearm_gym.eval.robomme import robomme_oracle

    assert info["grounded_subgoal_online"] is SECRET and "oracle" not in info
    assert robomme_oracle(info)["subgoal"] is SECRET and robomme_oracle(info)["simple_subgoal"] is SECRET
    assert all(o["subgoal"] == "" for o in seen)  # the adapter proposes nothing itself
    assert all(o["instruction"] == episode[0]["obs"]["instruction"] for o in seen)
    assert obs["front_depth"].dtype == np.float32 and obs["front_depth"].shape[-1] == 1


def test_adapter_converts_units_and_marks_the_conditioning_video():
    K = np.array([[100.0, 0, 64], [0, 100.0, 64], [0, 0, 1]])
    E = np.hstack([np.eye(3), [[0.0], [0.0], [1.0]]])
    n = 3
    raw = {
        "front_rgb_list": [np.full((128, 128, 3), i, np.uint8) for i in range(n)],
        "front_depth_list": [np.full((128, 128, 1), 1234, np.int16)] * n,
        "eef_state_list": [np.array([0.1, 0.2, 0.3, 0.0, 0.0, np.pi / 2])] * n,
        "gripper_state_list": [np.array([0.02, 0.03])] * n,
        "front_camera_extrinsic_list": [E] * n,
    }
    adapter = RoboMMEAdapter(intrinsic=K, goal_index=1)
    obs, info = adapter.convert(raw, {"task_goal": ["first", "second"]}, reset=True)
    assert obs["instruction"] == "second"
    assert np.allclose(obs["front_depth"], 1.234) and obs["front_depth"].shape == (128, 128, 1)
    assert np.allclose(obs["ee_pose"], [0.1, 0.2, 0.3, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-6)
    assert np.isclose(obs["gripper"][0], 0.05)
    assert [f["demonstration"] for f in info["frames"]] == [True, True, False]
    assert obs["front_rgb"][0, 0, 0] == n - 1  # the current view is the list's last entry
    _, info = adapter.convert(raw, {"task_goal": ["first", "second"]}, reset=False)
    assert not any(f["demonstration"] for f in info["frames"])
    assert [f["elapsed_steps"] for f in info["frames"]] == [4, 5, 6]


def test_rpy_to_quaternion_matches_composed_rotations():
    from scipy.spatial.transform import Rotation

    for rpy in ([0.3, -0.2, 1.1], [np.pi, 0.0, 0.0], [0.0, 0.5, -2.0]):
        q = Rotation.from_euler("xyz", rpy).as_quat()  # x, y, z, w
        ours = rpy_to_quat_wxyz(rpy)
        assert np.allclose(ours, [q[3], *q[:3]]) or np.allclose(ours, [-q[3], *(-q[:3])])


def test_bad_robomme_input_names_what_is_expected():
    adapter = RoboMMEAdapter()
    with pytest.raises(KeyError, match="front_depth_list"):
        adapter.convert({"front_rgb_list": [np.zeros((4, 4, 3), np.uint8)]}, {"task_goal": ["x"]}, reset=True)
    raw = {
        "front_rgb_list": [np.zeros((4, 4, 3), np.uint8)],
        "front_depth_list": [np.zeros((4, 4), np.int16)],
        "eef_state_list": [np.zeros(6)],
        "gripper_state_list": [np.zeros(2)],
        "front_camera_extrinsic_list": [np.zeros((3, 4))],
    }
    with pytest.raises(KeyError, match="intrinsic"):
        adapter.convert(raw, {"task_goal": ["x"]}, reset=True)
    with pytest.raises(KeyError, match="task_goal"):
        RoboMMEAdapter(intrinsic=np.eye(3)).convert(raw, {}, reset=True)
    with pytest.raises(ValueError, match="differ in length"):
        RoboMMEAdapter(intrinsic=np.eye(3)).convert(
            {**raw, "eef_state_list": [np.zeros(6)] * 2}, {"task_goal": ["x"]}, reset=True
        )
    fake = RecordedRoboMME([], "x")
    with pytest.raises(ValueError, match="composer="):
        MemoryWrapper(fake, adapter="robomme")
    with pytest.raises(ValueError, match="accepted"):
        MemoryWrapper(fake, adapter="habitat", composer=lambda obs: "wait")


def test_memory_without_the_adapter_says_which_option_to_pass():
    from simplearm_gym.memory.agent import SimpleARMMemory

    with pytest.raises(KeyError, match="adapter='robomme'"):
        SimpleARMMemory().reset({"front_rgb_list": []}, [])
    assert parse_subgoal("pick up the green cube at <77, 170> for the first time").point == (77, 170)


# ---------------------------------------------------------------------------------------- the bridge
K_TEST = np.array([[100.0, 0, 64], [0, 100.0, 64], [0, 0, 1]])
E_TEST = np.hstack([np.eye(3), [[0.0], [0.0], [1.0]]])
SWAP_CHOICES = [
    {"label": "a", "action": "press the first button", "need_parameter": False},
    {"label": "b", "action": "press the second button", "need_parameter": False},
    {"label": "c", "action": "pick up the container", "need_parameter": True},
    {"label": "d", "action": "put down the container", "need_parameter": False},
]
STOP_CHOICES = [
    {"label": "a", "action": "move to the top of the button to prepare", "need_parameter": False},
    {"label": "b", "action": "remain static", "need_parameter": False},
    {"label": "c", "action": "press button to stop the cube", "need_parameter": False},
]


def robomme_frames(n, size=32, **override):
    raw = {
        "front_rgb_list": [np.full((size, size, 3), i, np.uint8) for i in range(n)],
        "front_depth_list": [np.full((size, size, 1), 1000, np.int16)] * n,
        "eef_state_list": [np.zeros(6)] * n,
        "gripper_state_list": [np.array([0.04, 0.04])] * n,
        "front_camera_extrinsic_list": [E_TEST] * n,
    }
    raw.update(override)
    return raw


def test_clock_follows_the_simulator_when_the_env_reports_its_steps():
    adapter = RoboMMEAdapter(intrinsic=K_TEST)
    _, info = adapter.convert(robomme_frames(3), {"task_goal": ["x"], "elapsed_steps": 0}, reset=True)
    assert [f["elapsed_steps"] for f in info["frames"]] == [0, 0, 0] and info["clock"] == "simulator"
    # RoboMME returns fewer frames than the steps it simulated: the frames spread over those steps
    _, info = adapter.convert(robomme_frames(4), {"task_goal": ["x"], "elapsed_steps": 40}, reset=False)
    assert [f["elapsed_steps"] for f in info["frames"]] == [10, 20, 30, 40] and info["elapsed_steps"] == 40
    # without a reported clock, one step per frame
    counted = RoboMMEAdapter(intrinsic=K_TEST)
    counted.convert(robomme_frames(2), {"task_goal": ["x"]}, reset=True)
    _, info = counted.convert(robomme_frames(2), {"task_goal": ["x"]}, reset=False)
    assert [f["elapsed_steps"] for f in info["frames"]] == [3, 4] and info["clock"] == "frames"


def test_both_intrinsics_come_from_the_info():
    wrist = np.array([[50.0, 0, 16], [0, 50.0, 16], [0, 0, 1]])
    obs, _ = RoboMMEAdapter().convert(
        robomme_frames(1),
        {"task_goal": ["x"], "front_camera_intrinsic": K_TEST, "wrist_camera_intrinsic": wrist},
        reset=True,
    )
    assert np.allclose(obs["front_intrinsic"], K_TEST) and np.allclose(obs["wrist_intrinsic"], wrist)
    obs, _ = RoboMMEAdapter().convert(
        robomme_frames(1), {"task_goal": ["x"], "front_camera_intrinsic": K_TEST}, reset=True
    )
    assert np.allclose(obs["wrist_intrinsic"], K_TEST)  # none given: the front one stands in


def test_robomme_commands_read_back_as_the_subgoals_they_execute():
    adapter = RoboMMEAdapter(intrinsic=K_TEST)
    obs, _ = adapter.convert(
        robomme_frames(1), {"task_goal": ["x"], "available_multi_choices": SWAP_CHOICES}, reset=True
    )
    assert [c["label"] for c in obs["available_choices"]] == ["a", "b", "c", "d"]
    sg = adapter.read_command({"choice": "C", "point": [40, 12]})
    assert (sg.verb, sg.point, sg.text()) == ("pick", (40, 12), "pick up the container at <40, 12>")
    assert adapter.read_command({"choice": "b"}).text() == "press the second button"
    assert adapter.read_command({"choice": "d"}).verb == "put_down"
    with pytest.raises(ValueError, match="not among the offered choices.*A='press the first button'"):
        adapter.read_command({"choice": "E"})


def test_subgoals_become_the_matching_robomme_command():
    adapter = RoboMMEAdapter(intrinsic=K_TEST)
    adapter.convert(robomme_frames(1), {"task_goal": ["x"], "available_multi_choices": SWAP_CHOICES}, reset=True)
    assert adapter.to_command("press the second button at <20, 30>") == {"choice": "B"}
    assert adapter.to_command("press the first button") == {"choice": "A"}
    assert adapter.to_command("pick up the container at <99, 168> that hides the blue cube") == {
        "choice": "C",
        "point": [99, 168],
    }
    assert adapter.to_command("put down the container") == {"choice": "D"}
    with pytest.raises(ValueError, match="needs a point"):
        adapter.to_command(Subgoal("pick", "pick up the container", ()))
    with pytest.raises(ValueError, match="matches none of the offered RoboMME choices"):
        adapter.to_command("move left")
    # a timed press: remain static until the press must start
    timed = RoboMMEAdapter(intrinsic=K_TEST, press_lead_steps=30)
    timed.convert(
        robomme_frames(1),
        {"task_goal": ["x"], "available_multi_choices": STOP_CHOICES, "elapsed_steps": 100},
        reset=True,
    )
    press = "press the button at <10, 10> to stop the cube on the target at step 200"
    assert timed.to_command(press) == {"choice": "B"}
    timed.convert(
        robomme_frames(1),
        {"task_goal": ["x"], "available_multi_choices": STOP_CHOICES, "elapsed_steps": 175},
        reset=False,
    )
    assert timed.to_command(press) == {"choice": "C"}
    assert timed.to_command("move to the top of the button at <10, 10>") == {"choice": "A"}


def test_a_timed_press_that_would_land_early_waits_however_long_the_last_wait_was():
    def at(adapter, step, reset=False):
        adapter.convert(
            robomme_frames(1),
            {"task_goal": ["x"], "available_multi_choices": STOP_CHOICES, "elapsed_steps": step},
            reset=reset,
        )

    press = "press the button at <10, 10> to stop the cube on the target at step 200"
    adapter = RoboMMEAdapter(intrinsic=K_TEST, press_lead_steps=30)
    at(adapter, 0, reset=True)
    assert adapter.to_command(press) == {"choice": "B"}
    at(adapter, 100)  # that wait took 100 steps; a press now still comes 70 early
    assert adapter.to_command(press) == {"choice": "B"}
    at(adapter, 162)  # 8 steps early: a miss for certain, while the next wait may be short
    assert adapter.to_command(press) == {"choice": "B"}
    at(adapter, 168)  # 2 steps early: within the tolerance
    assert adapter.to_command(press) == {"choice": "C"}
    at(adapter, 190)  # late: press at once
    assert adapter.to_command(press) == {"choice": "C"}


class ChoiceEnv:
    """A RoboMME-like environment in multi-choice mode that keeps the commands it was sent."""

    observation_space = action_space = None

    def __init__(self):
        self.sent = []

    def _out(self):
        return robomme_frames(2), {
            "task_goal": ["press the first button, then pick up the container"],
            "front_camera_intrinsic": K_TEST,
            "available_multi_choices": SWAP_CHOICES,
            "elapsed_steps": 10 * len(self.sent),
        }

    def reset(self, seed=None, options=None):
        self.sent = []
        return self._out()

    def step(self, action):
        self.sent.append(action)
        obs, info = self._out()
        return obs, 0.0, False, False, info


def test_memory_wrapper_closes_the_loop_on_robomme_commands():
    inner = ChoiceEnv()
    env = MemoryWrapper(inner, adapter="robomme", composer=lambda obs: "press the first button")
    obs, _ = env.reset()
    env.step(obs["subgoal"])  # a subgoal: sent as RoboMME's command
    env.step({"choice": "C", "point": [5, 6]})  # a RoboMME command: passed on, read back
    assert inner.sent[0] == {"choice": "A"} and inner.sent[1] == {"choice": "C", "point": [5, 6]}
    assert env.records[-1]["proposal"] == "press the first button"


@pytest.mark.parametrize(
    "override, message",
    [
        ({"front_rgb_list": [np.zeros((32, 32), np.uint8)]}, r"front_rgb_list\[0\] must be \(H, W, 3\)"),
        ({"front_rgb_list": [np.full((32, 32, 3), 300.0)]}, r"front_rgb_list\[0\] must be uint8"),
        ({"front_depth_list": [np.full((32, 32), np.nan, np.float32)]}, r"front_depth_list\[0\] has non-finite"),
        ({"front_depth_list": [np.zeros((16, 16), np.int16)]}, r"front_depth_list\[0\] must be \(32, 32\)"),
        ({"eef_state_list": [np.zeros(3)]}, r"eef_state_list\[0\] must be 6 finite numbers"),
        ({"front_camera_extrinsic_list": [np.zeros((3, 3))]}, r"front_camera_extrinsic_list\[0\] must be a finite 3x4"),
        ({"gripper_state_list": [np.array([np.inf, 0.0])]}, r"gripper_state_list\[0\] must be finite"),
    ],
)
def test_malformed_robomme_observations_name_the_key_and_what_is_expected(override, message):
    with pytest.raises(ValueError, match=message):
        RoboMMEAdapter(intrinsic=K_TEST).convert(robomme_frames(1, **override), {"task_goal": ["x"]}, reset=True)
    with pytest.raises(ValueError, match="available_multi_choices.*'label'"):
        RoboMMEAdapter(intrinsic=K_TEST).convert(
            robomme_frames(1), {"task_goal": ["x"], "available_multi_choices": ["a"]}, reset=True
        )


def test_an_env_without_frames_is_read_one_observation_per_step_with_a_warning():
    from simplearm_gym.wrappers.memory import MemoryWrapper as Wrapper

    class NoFrames:
        observation_space = action_space = None

        def __init__(self):
            self.adapter = RoboMMEAdapter(intrinsic=K_TEST)

        def _obs(self, reset):
            obs, _ = self.adapter.convert(robomme_frames(1), {"task_goal": ["press the button"]}, reset=reset)
            obs["subgoal"] = "press the button at <3, 4>"
            return obs

        def reset(self, seed=None, options=None):
            return self._obs(True), {}

        def step(self, action):
            return self._obs(False), 0.0, False, False, {}

    env = Wrapper(NoFrames())
    with pytest.warns(UserWarning, match="no info\\['frames'\\]"):
        obs, _ = env.reset()
    seen = []
    env.memory.observe = lambda executed, frames: seen.append(frames)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once only
        env.step(obs["subgoal"])
        env.step(obs["subgoal"])
    assert [len(f) for f in seen] == [1, 1] and [f[0]["elapsed_steps"] for f in seen] == [1, 2]
    assert not seen[0][0]["demonstration"] and seen[0][0]["front_rgb"].shape == (32, 32, 3)
