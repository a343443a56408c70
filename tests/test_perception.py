"""Perception tools on rendered frames, checked against the simulator's ground truth."""

import cv2
import numpy as np
import pytest

from simplearm_gym.memory.perception import Camera, FlowTracker, detect


def test_camera_geometry_round_trips(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="oracle")
    obs, _ = env.reset(seed=31)
    cam = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
    world = np.array([-0.1, 0.05, 0.0])
    pix = cam.project(world)
    assert np.allclose(cam.ray_point_on_plane(pix, 0.0)[:2], world[:2], atol=0.004)
    h = cam.heights(obs["front_depth"])
    assert abs(float(np.median(h[200:, :])) - 0.0) < 0.005  # the near table is at z = 0


def test_detections_match_the_scene(env_factory):
    env = env_factory("ButtonUnmaskSwap", composer="oracle")
    obs, info = env.reset(seed=31)
    cam = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
    cubes = {b.color: b for b in detect(obs["front_rgb"], obs["front_depth"], cam, kinds=("cube",))}
    task = env.unwrapped.task
    assert set(cubes) == {"red", "green", "blue"}  # the reveal: cubes visible, containers away
    for color, blob in cubes.items():
        assert np.linalg.norm(blob.position[:2] - task.position(f"cube_{color}")[:2]) < 0.02
    obs, _, _, _, info = env.step(obs["subgoal"])  # containers are down by now
    conts = [b for b in detect(obs["front_rgb"], obs["front_depth"], cam, kinds=("container",))]
    truth = info["oracle"]["container_positions"]
    for name, xy in truth.items():
        d = min(np.linalg.norm(b.position[:2] - np.array(xy)) for b in conts)
        assert d < 0.03, (name, d)


def test_peg_ends_are_found_one_by_one_with_their_colours(env_factory):
    from simplearm_gym.memory.perception import hue_distance

    env = env_factory("InsertPeg", composer="oracle")
    obs, _ = env.reset(seed=31)
    cam = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
    ends = detect(obs["front_rgb"], obs["front_depth"], cam, kinds=("peg",))
    task = env.unwrapped.task
    truth = {(p, e): task.end_centre(p, e)[:2] for p in task.pegs for e in ("head", "tail")}
    assert len(ends) == len(truth) == 6
    found = {}
    for blob in ends:  # each detection lies on one end (the visible faces pull it ~2 cm toward the camera)
        key = min(truth, key=lambda k: np.linalg.norm(truth[k] - blob.position[:2]))
        assert np.linalg.norm(truth[key] - blob.position[:2]) < 0.035
        found[key] = blob.anchor[0]
    assert len(found) == 6
    heads = [found[(p, "head")] for p in task.pegs]
    assert all(hue_distance(h, found[(p, "tail")]) > 60 for p, h in zip(task.pegs, heads))  # the ends differ
    assert max(hue_distance(a, b) for a in heads for b in heads) < 5  # the pegs look alike


def test_pastel_peg_ends_of_robomme_are_found():
    """RoboMME's lightest pastel pegs (pale green and lavender links, S 27-38 on its wooden table): one
    of its train scenes' first frame, three pegs lying on the table beside a box."""
    from pathlib import Path

    from simplearm_gym.memory.perception import denoise, hue_distance

    frame = np.load(Path(__file__).parent / "data" / "robomme_insertpeg_frame.npz")
    cam = Camera(frame["front_intrinsic"], frame["front_extrinsic"])
    rgb, depth = denoise(frame["front_rgb"]), frame["front_depth"].astype(np.float32)
    ends = detect(rgb, depth, cam, kinds=("peg",), exclude=frame["ee_pose"][:3])
    assert len(ends) == 6
    hues = sorted(float(b.anchor[0]) for b in ends)
    assert hue_distance(hues[0], hues[2]) < 10 and hue_distance(hues[3], hues[5]) < 10  # two colours, 3 each
    assert hue_distance(hues[0], hues[5]) > 60
    assert all(0.0 < b.position[2] < 0.04 for b in ends)  # on the table, not the box


def test_orange_peg_ends_beside_an_orange_table_and_box_are_found():
    """RoboMME pegs with an orange and a blue link (the orange of the same hue as its wooden table and
    its box): one of its train scenes' first frame, three pegs and the box."""
    from pathlib import Path

    from simplearm_gym.memory.perception import denoise, hue_distance

    frame = np.load(Path(__file__).parent / "data" / "robomme_insertpeg_warm_frame.npz")
    cam = Camera(frame["front_intrinsic"], frame["front_extrinsic"])
    rgb, depth = denoise(frame["front_rgb"]), frame["front_depth"].astype(np.float32)
    ends = detect(rgb, depth, cam, kinds=("peg",), exclude=frame["ee_pose"][:3])
    assert len(ends) == 6  # three of each colour; none on the box
    warm = [b for b in ends if hue_distance(float(b.anchor[0]), 13) < 10]
    assert len(warm) == 3 and all(0.0 < b.position[2] < 0.04 for b in ends)
    for b in warm:  # each orange end beside a blue one: the two links of one peg
        assert min(np.linalg.norm(b.position[:2] - c.position[:2]) for c in ends if c not in warm) < 0.08


def test_flow_tracker_follows_a_moving_patch():
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (64, 64, 3), dtype=np.uint8)
    img0 = np.zeros((128, 128, 3), np.uint8)
    img1 = np.zeros((128, 128, 3), np.uint8)
    img0[30:94, 30:94] = base
    img1[33:97, 35:99] = base  # moved by (3, 5)
    tr = FlowTracker()
    tr.step(img0, np.array([[60.0, 60.0]]))
    pts, ok = tr.step(img1, np.array([[60.0, 60.0]]))
    assert ok[0] and np.allclose(pts[0], [63, 65], atol=0.5)


def test_hue_mask_is_the_circular_hue_interval():
    from simplearm_gym.memory.perception import hue_mask

    rng = np.random.default_rng(0)
    hsv = np.stack(
        [rng.integers(0, 180, (64, 64)), rng.integers(0, 256, (64, 64)), rng.integers(0, 256, (64, 64))], -1
    ).astype(np.uint8)
    for centre, half, smin, vmin in [(0, 6, 190, 90), (60, 10, 190, 90), (175, 10, 0, 0), (3, 10, 5, 5)]:
        dh = np.abs(((hsv[..., 0].astype(int) - centre + 90) % 180) - 90)
        expected = (dh <= half) & (hsv[..., 1] >= smin) & (hsv[..., 2] >= vmin)
        assert (hue_mask(hsv, (centre, half, smin, vmin)) == expected).all()


def test_noise_estimate_separates_renders_from_camera_noise():
    from simplearm_gym.memory.perception import NOISE_SMOOTH_ABOVE, denoise, noise_sigma

    rng = np.random.default_rng(1)
    ys, xs = np.mgrid[:128, :128]
    smooth = np.stack([80 + ys * 0.5, 90 + xs * 0.3, 70 + 0 * xs], -1)  # shading, no noise
    clean = smooth.astype(np.uint8)
    noisy = np.clip(smooth + rng.normal(0, 10, smooth.shape), 0, 255).astype(np.uint8)
    assert noise_sigma(clean) < NOISE_SMOOTH_ABOVE < noise_sigma(noisy)
    assert 8 < noise_sigma(noisy) < 12
    assert denoise(clean) is clean and noise_sigma(denoise(noisy)) < NOISE_SMOOTH_ABOVE


def test_detection_cut_to_the_workspace_finds_what_the_whole_image_does(env_factory):
    from simplearm_gym.memory.perception import _detect

    env = env_factory("ButtonUnmaskSwap", composer="oracle")
    obs, _ = env.reset(seed=31)
    cam = Camera(obs["front_intrinsic"], obs["front_extrinsic"])
    y0, y1, x0, x1 = cam.roi(obs["front_rgb"].shape)
    assert (y1 - y0) * (x1 - x0) < obs["front_rgb"].shape[0] * obs["front_rgb"].shape[1]  # a real cut
    kinds = ("cube", "container", "button", "target", "flash", "block")
    key = lambda b: (b.kind, str(b.color), b.centroid, b.bbox, b.area)  # noqa: E731
    cut = sorted(detect(obs["front_rgb"], obs["front_depth"], cam, kinds=kinds), key=key)
    whole = sorted(_detect(obs["front_rgb"], obs["front_depth"], Camera(cam.K, cam.E), kinds, 8, None), key=key)
    assert [key(b) for b in cut] == [key(b) for b in whole] and cut
    assert all(np.allclose(a.position, b.position) for a, b in zip(cut, whole))


def test_flat_or_standing_is_told_by_shape_and_fingers_hide_a_cube_top():
    from simplearm_gym.memory.perception import Blob, hidden_by_fingers

    def blob(top, extent, middle, occluded=False, xy=(0.0, 0.0)):
        return Blob(
            "cube", "red", (0.0, 0.0), (0, 0, 1, 1), 50, np.array([*xy, middle]), None, top, extent, middle, occluded
        )

    assert not blob(0.041, 0.034, 0.040).flat  # a 4 cm cube (ours)
    assert not blob(0.021, 0.018, 0.020).flat  # a 2 cm cube (RoboMME)
    assert blob(0.005, 0.048, 0.004).flat  # our lit target's disc
    assert blob(0.020, 0.038, 0.018).flat  # RoboMME's red flash disc, 2 cm tall and 4 cm wide
    assert not blob(0.020, 0.038, 0.004).flat  # as low as wide but not level: a cube beside a lying stick
    half = blob(0.022, 0.034, 0.015, occluded=True, xy=(0.037, 0.092))  # fingers closing hide the top
    assert half.flat and hidden_by_fingers(half, np.array([0.017, 0.092, 0.02]))
    assert not hidden_by_fingers(half, np.array([0.017, 0.092, 0.09]))  # the hand hovers high above
    assert not hidden_by_fingers(half, np.array([0.20, 0.092, 0.02]))  # the hand is elsewhere
    assert not hidden_by_fingers(blob(0.022, 0.034, 0.015, xy=(0.037, 0.092)), np.array([0.017, 0.092, 0.02]))


def test_components_are_labelled_in_image_coordinates():
    from simplearm_gym.memory.perception import components, split_components

    mask = np.zeros((120, 160), bool)
    mask[40:50, 100:112] = True
    mask[80:83, 20:30] = True
    labels, comps = components(mask, 6)
    boxes = sorted((int(st[1]), int(st[0]), int(st[3]), int(st[2]), int(st[4])) for _, st, _ in comps)
    assert boxes == [(40, 100, 10, 12, 120), (80, 20, 3, 10, 30)]
    for i, st, c in comps:
        ys, xs = np.nonzero(labels == i)
        assert np.allclose(c, [xs.mean(), ys.mean()])
    discs = np.zeros((120, 160), np.uint8)  # two discs touching at a neck come apart, where they lie
    cv2.circle(discs, (60, 70), 10, 1, -1)
    cv2.circle(discs, (80, 70), 10, 1, -1)
    _, parts = split_components(discs > 0, 6)
    centres = sorted(tuple(np.round(c).astype(int)) for _, _, c in parts)
    assert len(parts) == 2 and abs(centres[0][0] - 60) <= 2 and abs(centres[1][0] - 80) <= 2
    assert all(abs(c[1] - 70) <= 1 for c in centres)


def test_denoiser_keeps_the_choice_between_estimates():
    from simplearm_gym.memory.perception import NOISE_SMOOTH_ABOVE, Denoiser, noise_sigma

    rng = np.random.default_rng(0)
    clean = np.full((64, 64, 3), 120, np.uint8)
    noisy = np.clip(clean + rng.normal(0, 10, clean.shape), 0, 255).astype(np.uint8)
    d = Denoiser(every=3)
    assert d(clean) is clean  # first frame: estimated clean
    assert d(noisy) is noisy and d(noisy) is noisy  # the clean estimate holds until the next one
    smoothed = d(noisy)  # fourth frame: estimated again, noisy
    assert smoothed is not noisy and noise_sigma(smoothed) < NOISE_SMOOTH_ABOVE
    assert d(clean) is not clean  # the noisy estimate holds
    with pytest.raises(ValueError, match="every"):
        Denoiser(every=0)


def test_hue_mask_is_a_window_on_the_hue_circle():
    from simplearm_gym.memory.perception import hue_mask

    h, s, v = np.meshgrid(np.arange(180), np.arange(0, 256, 15), np.arange(0, 256, 15), indexing="ij")
    hsv = np.stack([h, s, v], -1).reshape(180, -1, 3).astype(np.uint8)
    for centre, half, smin, vmin in ((0, 6, 190, 90), (175, 10, 120, 120), (5, 8, 100, 80), (120, 10, 190, 90)):
        gap = np.abs(hsv[..., 0].astype(int) - centre)
        want = (np.minimum(gap, 180 - gap) <= half) & (hsv[..., 1] >= smin) & (hsv[..., 2] >= vmin)
        got = hue_mask(hsv, (centre, half, smin, vmin))
        assert got.dtype == bool and np.array_equal(got, want), (centre, half)
        assert np.array_equal(hue_mask(cv2.split(hsv), (centre, half, smin, vmin)), want)


def test_a_purple_cube_is_a_block_not_a_target():
    """A target shows pale rings within its purple; RoboMME's StopCube mover may be a cube of the
    target's own purple, purple throughout (one of its train scenes, the cube away from the target)."""
    from pathlib import Path

    from simplearm_gym.memory.perception import denoise

    frame = np.load(Path(__file__).parent / "data" / "robomme_stopcube_purple_cube_frame.npz")
    cam = Camera(frame["front_intrinsic"], frame["front_extrinsic"])
    rgb, depth = denoise(frame["front_rgb"]), frame["front_depth"].astype(np.float32)
    blobs = detect(rgb, depth, cam, kinds=("target", "block"), exclude=frame["ee_pose"][:3])
    targets = [b for b in blobs if b.kind == "target"]
    assert len(targets) == 1 and targets[0].top < 0.02  # the ringed disc only
    cube = [b for b in blobs if b.kind == "block" and np.linalg.norm(b.position[:2] - (-0.07, 0.30)) < 0.03]
    assert len(cube) == 1 and cube[0].top > 0.025
