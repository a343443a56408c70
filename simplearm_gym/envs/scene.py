"""Builders for the objects that recur across the tasks.

Each builder returns a ManiSkill ``Actor`` or ``Articulation``.  Sizes are in metres and follow
RoboMME's ``utils/object_generation.py``; the code is ours.
"""

from __future__ import annotations

import sapien
from mani_skill.envs.scene import ManiSkillScene

CUBE_HALF_SIZE = 0.02
HIDDEN_CUBE_HALF_SIZE = 0.0167
CONTAINER_INNER_HALF = 0.025
CONTAINER_WALL = 0.005
CONTAINER_HEIGHT = 0.05
CONTAINER_REST_Z = 0.052  # origin height when the container stands on the table
CONTAINER_HANDLE_HALF = 0.02
BUTTON_SCALE = 1.5
BUTTON_PRESS_DEPTH = 0.005  # a cap pushed down more than this counts as pressed
BUTTON_TRAVEL = 0.012

COLORS = {
    "red": (1.0, 0.0, 0.0),
    "green": (0.0, 1.0, 0.0),
    "blue": (0.0, 0.0, 1.0),
    "purple": (160 / 255, 32 / 255, 240 / 255),
    "grey": (128 / 255, 128 / 255, 128 / 255),
    "white": (1.0, 1.0, 1.0),
    "flash_red": (1.0, 0.05, 0.05),
}


def material(rgb, alpha: float = 1.0, roughness: float = 0.7) -> sapien.render.RenderMaterial:
    return sapien.render.RenderMaterial(base_color=[*rgb, alpha], roughness=roughness, metallic=0.0)


def _build(builder, name: str, body_type: str, initial_pose=None):
    builder.initial_pose = initial_pose if initial_pose is not None else sapien.Pose(p=[0, 0, -5])
    if body_type == "dynamic":
        return builder.build(name=name)
    if body_type == "kinematic":
        return builder.build_kinematic(name=name)
    return builder.build_static(name=name)


def build_cube(
    scene: ManiSkillScene,
    name: str,
    color,
    half_size: float = CUBE_HALF_SIZE,
    body_type: str = "dynamic",
    collision: bool = True,
):
    """A cube of pure RGB colour (``color`` is a name of :data:`COLORS` or an RGB triple)."""
    rgb = COLORS[color] if isinstance(color, str) else tuple(color)
    b = scene.create_actor_builder()
    if collision:
        b.add_box_collision(half_size=[half_size] * 3)
    b.add_box_visual(half_size=[half_size] * 3, material=material(rgb))
    return _build(b, name, body_type)


def build_container(scene: ManiSkillScene, name: str):
    """An upside-down open box with a cube handle on top; its origin is the top of its walls.

    Inner side 5 cm, walls 5 mm thick and 5 cm tall, a 4 mm roof, and a 4 cm handle that sticks out
    2 cm above the roof.  When it stands on the table its origin is at z = 0.052.
    """
    b = scene.create_actor_builder()
    mat = material((0.82, 0.80, 0.76))
    outer = CONTAINER_INNER_HALF + CONTAINER_WALL
    wall_hz = CONTAINER_HEIGHT / 2
    wall_z = -CONTAINER_REST_Z + wall_hz  # walls span [-0.052, -0.002]
    for sx, sy, hx, hy in (
        (1, 0, CONTAINER_WALL / 2, outer),
        (-1, 0, CONTAINER_WALL / 2, outer),
        (0, 1, CONTAINER_INNER_HALF, CONTAINER_WALL / 2),
        (0, -1, CONTAINER_INNER_HALF, CONTAINER_WALL / 2),
    ):
        off = CONTAINER_INNER_HALF + CONTAINER_WALL / 2
        pose = sapien.Pose(p=[sx * off, sy * off, wall_z])
        b.add_box_collision(pose=pose, half_size=[hx, hy, wall_hz])
        b.add_box_visual(pose=pose, half_size=[hx, hy, wall_hz], material=mat)
    roof = sapien.Pose(p=[0, 0, 0.0])  # spans z in [-0.002, 0.002], on top of the walls
    b.add_box_collision(pose=roof, half_size=[outer, outer, 0.002])
    b.add_box_visual(pose=roof, half_size=[outer, outer, 0.002], material=mat)
    handle = sapien.Pose(p=[0, 0, 0.022 - CONTAINER_HANDLE_HALF])  # top 2 cm above the roof
    b.add_box_collision(pose=handle, half_size=[CONTAINER_HANDLE_HALF] * 3)
    b.add_box_visual(pose=handle, half_size=[CONTAINER_HANDLE_HALF] * 3, material=mat)
    return _build(b, name, "dynamic")


def build_button(scene: ManiSkillScene, name: str, scale: float = BUTTON_SCALE):
    """A fixed button: a square base and a grey cap on a spring-loaded prismatic joint.

    The joint ``{name}_joint`` is 0 at rest and negative when pushed down; the caller sets its drive
    (stiffness 800, damping 40, target 0) after loading.
    """
    base_half = 0.025 * scale, 0.025 * scale, 0.005 * scale
    cap_r, cap_hh = 0.015 * scale, 0.006 * scale
    ab = scene.create_articulation_builder()
    base = ab.create_link_builder(parent=None)
    base.set_name(f"{name}_base")
    base.add_box_collision(pose=sapien.Pose(p=[0, 0, base_half[2]]), half_size=base_half)
    base.add_box_visual(
        pose=sapien.Pose(p=[0, 0, base_half[2]]), half_size=base_half, material=material((0.15, 0.15, 0.17))
    )
    cap = ab.create_link_builder(base)
    cap.set_name(f"{name}_cap")
    up = sapien.Pose(q=[0.7071068, 0, 0.7071068, 0])  # cylinder axis (x) -> z
    cap.add_cylinder_collision(pose=up, radius=cap_r, half_length=cap_hh)
    cap.add_cylinder_visual(pose=up, radius=cap_r, half_length=cap_hh, material=material((0.55, 0.55, 0.58)))
    cap.set_joint_name(f"{name}_joint")
    axis_up = sapien.Pose(p=[0, 0, 2 * base_half[2] + cap_hh], q=[0.7071068, 0, -0.7071068, 0])
    cap.set_joint_properties(
        type="prismatic",
        limits=[[-BUTTON_TRAVEL, 0.0]],
        pose_in_parent=axis_up,
        pose_in_child=sapien.Pose(q=axis_up.q),
        friction=0.0,
        damping=0.0,
    )
    ab.initial_pose = sapien.Pose(p=[0, 0, -5])
    return ab.build(name=name, fix_root_link=True)


def build_target(
    scene: ManiSkillScene,
    name: str,
    radius: float,
    thickness: float = 0.005,
    color="purple",
    body_type: str = "kinematic",
):
    """A visual-only disc of five concentric rings alternating ``color`` and white."""
    rgb = COLORS[color] if isinstance(color, str) else tuple(color)
    b = scene.create_actor_builder()
    for i in range(5):
        ring_rgb = rgb if i % 2 == 0 else COLORS["white"]
        b.add_cylinder_visual(
            pose=sapien.Pose(p=[0, 0, thickness / 2 + i * 1e-4], q=[0.7071068, 0, 0.7071068, 0]),
            radius=radius * (5 - i) / 5,
            half_length=thickness / 2,
            material=material(ring_rgb),
        )
    return _build(b, name, body_type)


def build_disc(
    scene: ManiSkillScene, name: str, radius: float, thickness: float = 0.002, color="white", alpha: float = 1.0
):
    """A flat visual-only disc (highlights under objects)."""
    rgb = COLORS[color] if isinstance(color, str) else tuple(color)
    b = scene.create_actor_builder()
    b.add_cylinder_visual(
        pose=sapien.Pose(p=[0, 0, thickness / 2], q=[0.7071068, 0, 0.7071068, 0]),
        radius=radius,
        half_length=thickness / 2,
        material=material(rgb, alpha),
    )
    return _build(b, name, "kinematic")


def build_sphere_marker(
    scene: ManiSkillScene, name: str, radius: float = 0.005, color=(0.93, 0.93, 0.93), alpha: float = 1.0
):
    """A visual-only sphere (the faint trail behind the stick tip).  RoboMME's spheres have opacity
    0.1; SAPIEN's default rasterizer draws alpha as black, so ours are small and pale instead."""
    rgb = COLORS[color] if isinstance(color, str) else tuple(color)
    b = scene.create_actor_builder()
    b.add_sphere_visual(radius=radius, material=material(rgb, alpha))
    return _build(b, name, "kinematic")


def build_binfill_board(scene: ManiSkillScene, name: str):
    """BinFill's light-brown 10 x 10 x 5 cm board with an 8 cm square through-hole (kinematic)."""
    b = scene.create_actor_builder()
    mat = material((0.80, 0.65, 0.45))
    half, hole, hz = 0.05, 0.04, 0.025
    side = (half - hole) / 2
    for sx, sy, hx, hy in ((1, 0, side, half), (-1, 0, side, half), (0, 1, hole, side), (0, -1, hole, side)):
        off = hole + side
        pose = sapien.Pose(p=[sx * off, sy * off, hz])
        b.add_box_collision(pose=pose, half_size=[hx, hy, hz])
        b.add_box_visual(pose=pose, half_size=[hx, hy, hz], material=mat)
    b.add_box_visual(
        pose=sapien.Pose(p=[0, 0, 0.0005]), half_size=[hole, hole, 0.0005], material=material((0.02, 0.02, 0.02))
    )
    return _build(b, name, "kinematic")


def build_peg(
    scene: ManiSkillScene,
    name: str,
    link_length: float,
    section: float = 0.02,
    head_color=(0.925, 0.451, 0.341),
    tail_color=(0.925, 0.451, 0.341),
):
    """A peg of two square links, ``head`` (+x) and ``tail`` (-x), joined end to end by a fixed joint."""
    ab = scene.create_articulation_builder()
    half = [link_length / 2, section / 2, section / 2]
    head = ab.create_link_builder(parent=None)
    head.set_name(f"{name}_head")
    head.add_box_collision(pose=sapien.Pose(p=[link_length / 2, 0, 0]), half_size=half)
    head.add_box_visual(pose=sapien.Pose(p=[link_length / 2, 0, 0]), half_size=half, material=material(head_color))
    tail = ab.create_link_builder(head)
    tail.set_name(f"{name}_tail")
    tail.add_box_collision(pose=sapien.Pose(p=[-link_length / 2, 0, 0]), half_size=half)
    tail.add_box_visual(pose=sapien.Pose(p=[-link_length / 2, 0, 0]), half_size=half, material=material(tail_color))
    tail.set_joint_name(f"{name}_joint")
    tail.set_joint_properties(type="fixed", limits=[], pose_in_parent=sapien.Pose(), pose_in_child=sapien.Pose())
    ab.initial_pose = sapien.Pose(p=[0, 0, -5])
    return ab.build(name=name, fix_root_link=False)


def build_box_with_hole(
    scene: ManiSkillScene,
    name: str,
    outer: float = 0.08,
    hole: float = 0.034,
    length: float = 0.10,
    color=(1.0, 0.824, 0.557),
):
    """InsertPeg's kinematic square tube: outer section 8 cm, hole 3.4 cm, along its local x axis."""
    b = scene.create_actor_builder()
    mat = material(color)
    wall = (outer - hole) / 2
    off = hole / 2 + wall / 2
    for sy, sz, hy, hz in (
        (1, 0, wall / 2, outer / 2),
        (-1, 0, wall / 2, outer / 2),
        (0, 1, hole / 2, wall / 2),
        (0, -1, hole / 2, wall / 2),
    ):
        pose = sapien.Pose(p=[0, sy * off, sz * off])
        b.add_box_collision(pose=pose, half_size=[length / 2, hy, hz])
        b.add_box_visual(pose=pose, half_size=[length / 2, hy, hz], material=mat)
    return _build(b, name, "kinematic")


def build_stick_obstacle(
    scene: ManiSkillScene, name: str, color, height: float = 0.10, thickness: float = 0.03, width: float = 0.06
):
    """RouteStick's kinematic slab standing between two targets."""
    rgb = COLORS[color] if isinstance(color, str) else tuple(color)
    b = scene.create_actor_builder()
    half = [thickness / 2, width / 2, height / 2]
    b.add_box_collision(pose=sapien.Pose(p=[0, 0, height / 2]), half_size=half)
    b.add_box_visual(pose=sapien.Pose(p=[0, 0, height / 2]), half_size=half, material=material(rgb))
    return _build(b, name, "kinematic")
