"""The RoboMME adapter: MemoryWrapper on the real benchmark's list-valued format.

RoboMME itself is not installed here (it needs gymnasium 0.29), so these tests build observations in
its format from one of our episodes, served by a minimal environment that uses no gymnasium 1.x
behaviour: plain ``reset``/``step`` methods and two space attributes.
"""
import numpy as np
import pytest

from simplearm_gym.subgoal import parse_subgoal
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
        cur = {k: step["obs"][k] for k in ("front_rgb", "front_depth", "wrist_rgb", "wrist_depth", "ee_pose",
                                           "joint_pos", "gripper", "wrist_extrinsic")}
        obs = to_robomme(frames + [cur], step["obs"])
        info = {"task_goal": [self.instruction, "another phrasing"], "status": "ongoing",
                "front_camera_intrinsic": step["obs"]["front_intrinsic"],
                "simple_subgoal_online": SECRET, "grounded_subgoal_online": SECRET}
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
    raw = {"front_rgb_list": [np.full((128, 128, 3), i, np.uint8) for i in range(n)],
           "front_depth_list": [np.full((128, 128, 1), 1234, np.int16)] * n,
           "eef_state_list": [np.array([0.1, 0.2, 0.3, 0.0, 0.0, np.pi / 2])] * n,
           "gripper_state_list": [np.array([0.02, 0.03])] * n,
           "front_camera_extrinsic_list": [E] * n}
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
    raw = {"front_rgb_list": [np.zeros((4, 4, 3), np.uint8)], "front_depth_list": [np.zeros((4, 4), np.int16)],
           "eef_state_list": [np.zeros(6)], "gripper_state_list": [np.zeros(2)],
           "front_camera_extrinsic_list": [np.zeros((3, 4))]}
    with pytest.raises(KeyError, match="intrinsic"):
        adapter.convert(raw, {"task_goal": ["x"]}, reset=True)
    with pytest.raises(KeyError, match="task_goal"):
        RoboMMEAdapter(intrinsic=np.eye(3)).convert(raw, {}, reset=True)
    with pytest.raises(ValueError, match="differ in length"):
        RoboMMEAdapter(intrinsic=np.eye(3)).convert({**raw, "eef_state_list": [np.zeros(6)] * 2},
                                                    {"task_goal": ["x"]}, reset=True)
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
