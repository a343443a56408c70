"""ImageNoise: perturb the camera images an agent sees, for robustness sweeps."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

RGB_KEYS = ("front_rgb", "wrist_rgb")


class ImageNoise(gym.Wrapper):
    """Add Gaussian pixel noise and scale brightness in every RGB image of ``obs`` and ``info["frames"]``.

    The simulator and its built-in composers are untouched; only what a wrapper above this one
    (such as :class:`~simplearm_gym.wrappers.memory.MemoryWrapper`) reads is perturbed.  The noise is
    drawn from a generator seeded by the episode's seed, so a sweep is repeatable.

    Args:
        env: an environment emitting SimpleARM observations.
        sigma: standard deviation of the additive Gaussian noise, in grey levels (0-255).
        brightness: multiplicative factor applied before the noise (``1.2`` is +20%).

    Example:
        >>> import gymnasium as gym
        >>> import simplearm_gym
        >>> from simplearm_gym.wrappers.noise import ImageNoise
        >>> env = ImageNoise(gym.make("SimpleARM/PatternLock-v0"), sigma=5.0)
        >>> obs, info = env.reset(seed=0)
        >>> obs["front_rgb"].dtype
        dtype('uint8')
    """

    def __init__(self, env: gym.Env, *, sigma: float = 0.0, brightness: float = 1.0):
        if sigma < 0:
            raise ValueError(f"sigma={sigma} must be >= 0 (grey levels)")
        if brightness <= 0:
            raise ValueError(f"brightness={brightness} must be > 0 (1.0 leaves images unchanged)")
        super().__init__(env)
        self.sigma = float(sigma)
        self.brightness = float(brightness)
        self._rng = np.random.default_rng(0)

    def perturb(self, image) -> np.ndarray:
        img = np.asarray(image).astype(np.float32) * self.brightness
        if self.sigma > 0:
            img += self._rng.normal(0.0, self.sigma, img.shape).astype(np.float32)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    def _apply(self, obs: dict, info: dict):
        obs = {k: (self.perturb(v) if k in RGB_KEYS else v) for k, v in obs.items()}
        if "frames" in info:
            info = dict(info)
            info["frames"] = [
                {k: (self.perturb(v) if k in RGB_KEYS else v) for k, v in f.items()} for f in info["frames"]
            ]
        return obs, info

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._rng = np.random.default_rng(int(info.get("episode_seed", seed or 0)))
        return self._apply(obs, info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = self._apply(obs, info)
        return obs, reward, terminated, truncated, info


def parse_noise(spec: str) -> dict:
    """``"clean"``, ``"gauss5"``, ``"bright+20"``, ``"bright-20"`` or a combination joined by ``,``."""
    kwargs = {"sigma": 0.0, "brightness": 1.0}
    for part in filter(None, spec.split(",")):
        if part == "clean":
            continue
        if part.startswith("gauss"):
            kwargs["sigma"] = float(part[len("gauss") :])
        elif part.startswith("bright"):
            kwargs["brightness"] = 1.0 + float(part[len("bright") :]) / 100.0
        else:
            raise ValueError(f"noise {part!r} not understood; accepted: clean, gauss<sigma>, bright<+-percent>")
    return kwargs
