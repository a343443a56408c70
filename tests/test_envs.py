"""The environment contract: spaces, determinism, observation content, options, errors, budget."""

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from simplearm_gym.envs.splits import episodes

from .conftest import tiered

OBS_KEYS = {
    "front_rgb",
    "front_depth",
    "wrist_rgb",
    "wrist_depth",
    "front_intrinsic",
    "front_extrinsic",
    "wrist_intrinsic",
    "wrist_extrinsic",
    "ee_pose",
    "joint_pos",
    "gripper",
    "instruction",
    "subgoal",
    "subgoal_verb",
    "subgoal_point",
    "subgoal_has_point",
}


@pytest.mark.parametrize("task", tiered())
def test_check_env_passes_in_subgoal_mode(env_factory, task):
    env = env_factory(task, composer="current_view", frame_interval=0)  # spaces and API, not frames
    check_env(env.unwrapped, skip_render_check=True)


def test_check_env_passes_with_the_memory_wrapper(env_factory):
    from simplearm_gym import MemoryWrapper

    check_env(
        MemoryWrapper(env_factory("ButtonUnmask", composer="current_view", frame_interval=0)), skip_render_check=True
    )


def test_the_reward_is_sparse_and_is_success_is_reported(env_factory):
    """1.0 on the step that ends in success, 0.0 on every other; ``info["is_success"]`` as SB3 reads it."""
    env = env_factory("ButtonUnmask", composer="oracle")
    obs, info = env.reset(seed=3)
    assert info["is_success"] is False
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(obs["subgoal"])
        rewards.append(reward)
        if terminated or truncated:
            break
    assert info["status"] == "success" and info["is_success"] is True
    assert rewards[-1] == 1.0 and set(rewards[:-1]) <= {0.0}


@pytest.mark.parametrize("task", tiered())
def test_same_seed_same_frames_and_oracle_subgoals(env_factory, task):
    env = env_factory(task, composer="oracle")

    def rollout(decisions=4):  # the first decisions: the demonstration, events, grasps and drops
        obs, info = env.reset(seed=1234)
        infos, proposals = [info], [obs["subgoal"]]
        for _ in range(decisions):
            obs, _, term, trunc, info = env.step(obs["subgoal"])
            infos.append(info)
            proposals.append(obs["subgoal"])
            if term or trunc:
                break
        frames = [f["front_rgb"].tobytes() + f["wrist_rgb"].tobytes() for i in infos for f in i["frames"]]
        return frames, proposals, [i["oracle"]["subgoal"] for i in infos], infos[-1]["status"]

    a, b = rollout(), rollout()
    assert len(a[0]) > 3
    assert a[0] == b[0], "frames differ between two runs of the same seed"
    assert a[1] == b[1] and a[2] == b[2]
    assert a[3] == b[3]


@pytest.mark.parametrize("task", tiered())
def test_observation_has_no_masks_ids_or_oracle_values(env_factory, task):
    env = env_factory(task, composer="current_view")
    obs, info = env.reset(seed=7)
    assert set(obs) == OBS_KEYS
    for frame in info["frames"]:
        assert not any("seg" in k or "oracle" in k or k.startswith("_") for k in frame)
    assert obs["front_rgb"].shape == (256, 256, 3) and obs["front_rgb"].dtype == np.uint8
    assert obs["wrist_rgb"].shape == (256, 256, 3)
    assert obs["front_depth"].dtype == np.float32 and 0.2 < float(np.median(obs["front_depth"])) < 2.0
    K = obs["front_intrinsic"]
    assert abs(K[0, 0] - 128) < 1 and abs(K[1, 1] - 128) < 1
    assert set(info) >= {"status", "frames", "oracle"}
    assert info["status"] == "ongoing"
    assert "subgoal" in info["oracle"] and "plan" in info["oracle"]


def test_front_camera_pose_matches_the_spec(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="current_view")
    obs, _ = env.reset(seed=0)
    E, K = obs["front_extrinsic"].astype(float), obs["front_intrinsic"].astype(float)
    cam = E[:, :3] @ np.array([-0.1, 0.0, 0.0]) + E[:, 3]
    v, u = (K @ cam)[1] / cam[2], (K @ cam)[0] / cam[2]
    assert abs(v - 85) < 2 and abs(u - 128) < 2  # the front camera: (-0.1, 0, 0) lands at row ~85, column 128
    cam = E[:, :3] @ np.array([-0.1, 0.1, 0.0]) + E[:, 3]
    assert (K @ cam)[0] / cam[2] > 128  # +y (robot's left) is image right


def test_instruction_override_and_its_errors(env_factory):
    env = env_factory("SwingXtimes", composer="current_view")
    obs, _ = env.reset(seed=3, options={"instruction": "swing the cube twice please"})
    assert obs["instruction"] == "swing the cube twice please"
    for bad in ("", "   ", 3, None):
        with pytest.raises(ValueError, match="options\\['instruction'\\] must be a non-empty string"):
            env.reset(seed=3, options={"instruction": bad})
    with pytest.raises(ValueError, match="accepted: 'instruction', 'episode', 'difficulty'"):
        env.reset(seed=3, options={"instrucion": "typo"})


def test_malformed_action_raises_and_names_the_field(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="current_view")
    env.reset(seed=5)
    with pytest.raises(ValueError, match="action\\['point'\\]"):
        env.step({"verb": 5, "point": (400, 10)})
    with pytest.raises(ValueError, match="action\\['verb'\\]"):
        env.step({"verb": 1000, "point": (10, 10)})
    with pytest.raises(ValueError, match="accepted"):
        env.step(["press"])


def test_actions_as_text_dict_or_subgoal_run_the_same(env_factory):
    from simplearm_gym.subgoal import parse_subgoal

    env = env_factory("ButtonUnmaskSwap", composer="oracle")
    outcomes = []
    for kind in ("text", "dict", "subgoal"):
        obs, _ = env.reset(seed=11)
        text = obs["subgoal"]
        action = {
            "text": text,
            "subgoal": parse_subgoal(text),
            "dict": {"verb": obs["subgoal_verb"], "point": obs["subgoal_point"]},
        }[kind]
        obs, _, _, _, info = env.step(action)
        outcomes.append((info["oracle"]["stage"], obs["front_rgb"].tobytes()))
    assert outcomes[0] == outcomes[1] == outcomes[2]
    assert outcomes[0][0] == 1  # the first button press was judged


def test_split_episodes_and_difficulties(env_factory):
    val = episodes("ButtonUnmaskSwap", "val")
    assert len(val) == 50
    assert [e.difficulty for e in val].count("easy") == 26
    assert [e.difficulty for e in val].count("medium") == 12
    env = env_factory("ButtonUnmaskSwap", composer="oracle", split="val")
    _, info = env.reset(options={"episode": 3})
    assert info["episode_seed"] == val[3].seed and info["difficulty"] == "hard"
    assert info["oracle"]["params"]["n_containers"] == 4
    with pytest.raises(ValueError, match="options\\['episode'\\]"):
        env.reset(options={"episode": 50})


def test_decision_budget_truncates_with_timeout(env_factory):
    env = env_factory("SwingXtimes", composer="oracle", max_decisions=2)
    obs, _ = env.reset(seed=4)
    obs, _, term, trunc, info = env.step(obs["subgoal"])
    assert not (term or trunc)
    obs, _, term, trunc, info = env.step(obs["subgoal"])
    assert trunc and not term and info["status"] == "timeout"
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(obs["subgoal"])


def test_low_level_control_mode(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="current_view", control="pd_joint_pos")
    obs, info = env.reset(seed=2)
    assert env.action_space.shape == (8,)
    action = np.concatenate([obs["joint_pos"], [1.0]]).astype(np.float32)
    obs, _, term, trunc, info = env.step(action)
    assert info["elapsed_steps"] == 1 and len(info["frames"]) == 1
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.float32))


def test_frames_carry_demonstration_flags(env_factory):
    env = env_factory("PatternLock", composer="oracle")
    obs, info = env.reset(seed=21)
    demo = [f for f in info["frames"] if f["demonstration"]]
    assert len(demo) >= 5
    assert not info["frames"][-1]["demonstration"]
    assert all(f["front_rgb"].shape == (256, 256, 3) for f in info["frames"])
    env2 = env_factory("SwingXtimes", composer="oracle")
    _, info2 = env2.reset(seed=21)
    assert not any(f["demonstration"] for f in info2["frames"])  # no video in SwingXtimes


def test_timed_wait_and_press_land_on_the_requested_steps(env_factory):
    env = env_factory("StopCube", composer="oracle", split="val")
    obs, info = env.reset(options={"episode": 0})
    obs, *_, info = env.step(obs["subgoal"])  # move to the top of the button to prepare
    button = info["oracle"]["subgoal_points"][0]
    t0 = info["elapsed_steps"]
    obs, *_, info = env.step("remain static for 7 steps")
    assert info["elapsed_steps"] == t0 + 7
    when = t0 + 40
    obs, *_, info = env.step(f"press the button at <{button[0]}, {button[1]}> to stop the cube at step {when}")
    assert info["oracle"]["pressed_at"] == when


def test_route_leg_is_judged_by_its_neighbour_and_its_way_round(env_factory):
    from simplearm_gym.subgoal import DEFAULT_PHRASES

    env = env_factory("RouteStick", composer="oracle", split="val", frame_interval=0)
    obs, info = env.reset(options={"episode": 3})
    first = info["oracle"]["legs"][0]
    side, rotation = first.split("_")[1:]
    start_y = float(obs["ee_pose"][1])
    obs, _, term, _, info = env.step(obs["subgoal"])  # the oracle's leg: the neighbour on that side
    assert not term and info["oracle"]["route_index"] == 1
    assert (obs["ee_pose"][1] > start_y) == (side == "left")  # left = larger world y
    assert (info["oracle"]["turns"][0] > 0) == (rotation == "clockwise")  # bulged left of the chord
    obs, info = env.reset(options={"episode": 3})
    other = "counterclockwise" if rotation == "clockwise" else "clockwise"
    _, _, term, _, info = env.step(DEFAULT_PHRASES[f"route_{side}_{other}"])  # right neighbour, wrong way round
    assert term and info["status"] == "fail"
