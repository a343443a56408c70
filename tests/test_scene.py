"""Scene builders and timed events, in a small scene of one object of each kind."""

import numpy as np
import pytest

from simplearm_gym.envs import scene as S
from simplearm_gym.envs.base import PlanStep, SimpleARMTask
from simplearm_gym.envs.events import Flash, HideObjects, HighlightObject, SwapObjects, Trail, smoothstep
from simplearm_gym.envs.sampling import Footprint, gap, sample_placements


class SceneZoo(SimpleARMTask):
    task_name = "SceneZoo"

    def build_scene(self):
        self.add_object("cube", "cube", S.build_cube(self.scene, "cube", "red"), color="red")
        self.add_object("c0", "container", S.build_container(self.scene, "c0"), rest_z=S.CONTAINER_REST_Z)
        self.add_object("c1", "container", S.build_container(self.scene, "c1"), rest_z=S.CONTAINER_REST_Z)
        art = S.build_button(self.scene, "button")
        self.add_object("button", "button", art, visible_link=art.links_map["button_cap"])
        self.add_object("target", "target", S.build_target(self.scene, "target", 0.04))
        self.add_object("disc", "marker", S.build_disc(self.scene, "disc", 0.05))
        self.add_object("board", "board", S.build_binfill_board(self.scene, "board"))
        self.add_object("peg", "peg", S.build_peg(self.scene, "peg", 0.05, head_color=(1, 0, 0), tail_color=(0, 1, 1)))
        self.add_object("box", "box", S.build_box_with_hole(self.scene, "box"))
        self.add_object("slab", "obstacle", S.build_stick_obstacle(self.scene, "slab", "blue"))
        self.spheres = [S.build_sphere_marker(self.scene, f"s{i}") for i in range(3)]

    def initialize_task(self, rng, difficulty):
        self.place_on_table("cube", (0.0, 0.0))
        self.place_on_table("c0", (0.1, -0.15))
        self.place_on_table("c1", (0.1, 0.15))
        from simplearm_gym.envs.events import set_actor_pose

        set_actor_pose(self.objects["button"].entity, [-0.2, 0.0, 0.0])
        set_actor_pose(self.objects["target"].entity, [-0.1, 0.2, 0.0])
        self.instruction = "look at the objects"

    def build_plan(self):
        return [
            PlanStep(
                "press the button",
                "press the button at <>",
                "press",
                success=lambda: self.button_pressed("button"),
                ground=("button",),
            )
        ]

    def build_events(self):
        self.swap = SwapObjects(
            5, 25, blocking=True, choose_pair=lambda t: (t.objects["c0"].entity, t.objects["c1"].entity)
        )
        self.hide = HideObjects(30, 34, objects=[self.objects["cube"].entity])
        self.light = HighlightObject(0, 10, marker=self.objects["disc"].entity, target=self.objects["cube"].entity)
        return [self.swap, self.hide, self.light]


@pytest.fixture(scope="module")
def zoo():
    task = SceneZoo(
        obs_mode="rgb+depth+segmentation",
        control_mode="pd_joint_pos",
        render_mode="rgb_array",
        sim_backend="physx_cpu",
        num_envs=1,
    )
    task.reset(seed=0)
    yield task
    task.close()


def test_objects_rest_where_placed_under_physics(zoo):
    for _ in range(20):
        zoo.tick(physics=True)
    assert abs(zoo.position("cube")[2] - 0.02) < 0.003
    assert abs(zoo.position("c0")[2] - S.CONTAINER_REST_Z) < 0.006 or zoo.swap.active(zoo.clock)


def test_swap_exchanges_positions_and_blocks(zoo):
    zoo.reset(seed=0)
    p0, p1 = zoo.position("c0").copy(), zoo.position("c1").copy()
    seen_blocking = False
    while zoo.clock < 26:
        zoo.tick(physics=False)
        seen_blocking |= zoo.blocking_event_active()
    assert seen_blocking
    assert np.allclose(zoo.position("c0")[:2], p1[:2], atol=1e-4)
    assert np.allclose(zoo.position("c1")[:2], p0[:2], atol=1e-4)


def test_hide_parks_then_restores(zoo):
    zoo.reset(seed=0)
    p = zoo.position("cube").copy()
    while zoo.clock < 31:
        zoo.tick(physics=False)
    assert zoo.is_parked(zoo.objects["cube"].entity)
    while zoo.clock < 34:
        zoo.tick(physics=False)
    assert np.allclose(zoo.position("cube"), p, atol=1e-4)


def test_highlight_follows_its_object_then_leaves(zoo):
    zoo.reset(seed=0)
    assert np.allclose(zoo.position("disc")[:2], zoo.position("cube")[:2], atol=1e-4)
    while zoo.clock < 10:
        zoo.tick(physics=False)
    assert zoo.is_parked(zoo.objects["disc"].entity)


def test_button_press_is_detected_and_springs_back(zoo):
    zoo.reset(seed=0)
    b = zoo.objects["button"]
    assert not zoo.button_pressed("button")
    zoo.set_button_depth(b, 0.008)
    assert zoo.button_pressed("button")
    zoo.judge()
    assert zoo.stage == 1 and zoo.succeeded
    for _ in range(20):
        zoo.tick(physics=True)
    assert zoo.button_depth("button") < 0.002  # the spring pushed the cap back up


def test_segmentation_grounds_every_object(zoo):
    zoo.reset(seed=0)
    frame = zoo.capture()
    for name in ("cube", "c0", "c1", "button", "target"):
        c = zoo.centroid(name, frame["_segmentation"])
        assert c is not None, name
        proj = zoo.project(zoo.position(name), frame["front_extrinsic"], frame["front_intrinsic"])
        assert np.hypot(c[0] - proj[0], c[1] - proj[1]) < 15, name
    red = frame["front_rgb"][frame["_segmentation"] == zoo._seg_index["cube"][0]]
    assert red[:, 0].mean() > 2 * red[:, 1].mean()  # the cube renders red


def test_flash_and_trail_show_and_fade(zoo):
    zoo.reset(seed=0)
    fl = Flash(zoo.objects["disc"].entity, zoo.objects["target"].entity, hold=3)
    fl.update(zoo, 0, True)
    assert not zoo.is_parked(zoo.objects["disc"].entity)
    for t in range(1, 5):
        fl.update(zoo, t, False)
    assert zoo.is_parked(zoo.objects["disc"].entity)
    tr = Trail(zoo.spheres, lifetime=4, every=1)
    tr.update(zoo, 0, np.array([0.0, 0.0, 0.05]))
    assert not zoo.is_parked(zoo.spheres[0])
    for t in range(1, 5):
        tr.update(zoo, t, np.array([0.0, 0.0, 0.5]))
    assert zoo.is_parked(zoo.spheres[0])


def test_footprint_gaps_and_sampling():
    a = Footprint(np.array([0.0, 0.0]), half=(0.03, 0.03))
    b = Footprint(np.array([0.1, 0.0]), half=(0.03, 0.03))
    assert abs(gap(a, b) - 0.04) < 1e-9
    c = Footprint(np.array([0.0, 0.1]), radius=0.02)
    assert abs(gap(a, c) - 0.05) < 1e-9
    rot = Footprint(np.array([0.07, 0.0]), half=(0.03, 0.03), yaw=np.pi / 4)
    assert gap(a, rot) < 0.07 - 0.06  # a rotated box reaches further
    rng = np.random.default_rng(0)
    feet = sample_placements(rng, [lambda r: Footprint(r.uniform(-0.1, 0.1, 2), half=(0.02, 0.02))] * 5, min_gap=0.02)
    assert all(gap(x, y) >= 0.02 for i, x in enumerate(feet) for y in feet[i + 1 :])
    assert smoothstep(0) == 0 and smoothstep(1) == 1 and smoothstep(0.5) == 0.5
