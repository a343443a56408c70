"""Subgoal-level discrete choices for RL (the offer and the wrapper's spaces)."""

import gymnasium as gym
import numpy as np
import pytest

from simplearm_gym.rl.choices import EnumeratingRng, composer_options
from simplearm_gym.subgoal import Subgoal


def test_every_draw_sequence_of_a_proposal_is_enumerated():
    def propose(rng):
        which = int(rng.integers(3))  # which container
        if rng.random() < 0.5:  # stop or go on
            return Subgoal("pick", "pick up the container at <>", ((10 * which, 5),))
        return Subgoal("put_down", "put down the container")

    options = composer_options(propose)
    assert {o.text() for o in options} == {
        "pick up the container at <0, 5>",
        "pick up the container at <10, 5>",
        "pick up the container at <20, 5>",
        "put down the container",
    }
    rng = EnumeratingRng((2, 1))
    assert rng.integers(1, 4) == 3 and rng.random() == 0.75 and rng.integers(5) == 0 and rng.sizes == [3, 2, 5]


def test_options_that_execute_the_same_are_one_choice():
    def propose(rng):
        nth = ("first", "second", "third")[int(rng.integers(3))]
        return Subgoal("move_to", f"move to the top of the target at <> for the {nth} time", ((40, 50),))

    assert len(composer_options(propose)) == 1


def test_choice_wrapper_spaces_pass_sb3_check_env():
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed: pip install -e .[rl]")
    from stable_baselines3.common.env_checker import check_env

    from simplearm_gym.rl.wrappers import SubgoalChoiceWrapper
    from simplearm_gym.wrappers.memory import MemoryWrapper

    env = SubgoalChoiceWrapper(
        MemoryWrapper(gym.make("SimpleARM/SwingXtimes-v0", frame_views="front"), memory_vector=True)
    )
    check_env(env, warn=True)
    obs, info = env.reset(options={"episode": 0})
    assert obs["mask"][0] == 1 and info["options"][0] == info["memory"]["subgoal"]
    with pytest.raises(ValueError, match="accepted: an int in 0..7"):
        env.step(9)
    obs, reward, *_ = env.step(np.int64(7))  # not offered: option 0 runs
    assert reward == 0.0


def test_a_small_image_of_the_current_view_is_observed_on_request():
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed: pip install -e .[rl]")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env

    from simplearm_gym.rl.agents import make_rl_env
    from simplearm_gym.rl.wrappers import SubgoalChoiceWrapper

    env = make_rl_env("SwingXtimes", "ppo", image_size=48)
    check_env(env, warn=True)
    obs, _ = env.reset(options={"episode": 0})
    assert obs["image"].shape == (48, 48, 3) and obs["image"].dtype == np.uint8 and obs["image"].std() > 0
    model = PPO("MultiInputPolicy", env, n_steps=16, batch_size=16)  # the image gets SB3's CNN
    assert "image" in model.policy.features_extractor.extractors
    assert 0 <= int(model.predict(obs, deterministic=True)[0]) < 8
    env.close()
    with pytest.raises(ValueError, match="image_size=20 not accepted; accepted: None .* 36..256"):
        SubgoalChoiceWrapper(gym.make("SimpleARM/SwingXtimes-v0", frame_interval=0), image_size=20)
    with pytest.raises(ValueError, match="not accepted for ppo-stack4: stacked images are not offered"):
        make_rl_env("SwingXtimes", "ppo-stack4", image_size=48)
