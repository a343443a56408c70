"""The memory modules' registry (no simulator): one place per module, unique names, typed frozen
state, an append-only memory vector."""

from __future__ import annotations

import dataclasses
import json

import pytest

from simplearm_gym.memory import registry
from simplearm_gym.memory.agent import SimpleARMMemory
from simplearm_gym.memory.modules import Module
from tests.episodes import ANSWERS, FOLDER

#: the memory vector's first 24 slots, as published with the RL results: fixed forever
PUBLISHED_VECTOR = (
    "family:",
    "family:bin_fill",
    "family:pick_times",
    "family:swing",
    "family:stop_cube",
    "family:unmask",
    "family:highlight",
    "family:repick",
    "family:placement_button",
    "family:placement_sequence",
    "family:manner",
    "family:insertion",
    "family:grid_route",
    "family:stick_route",
    "count_progress",
    "count_done",
    "route_progress",
    "route_active",
    "bound:0",
    "bound:1",
    "bound:2",
    "picks_progress",
    "rewritten",
    "read",
)

#: which modules each task's instruction builds, in reading order
MODULES_OF = {
    "BinFill": ["deposit_count"],
    "PickXtimes": ["pick_place_count"],
    "SwingXtimes": ["swing_count"],
    "StopCube": ["visit_count"],
    "ButtonUnmask": ["press_count", "binding"],
    "ButtonUnmaskSwap": ["press_count", "binding"],
    "VideoUnmask": ["binding"],
    "VideoUnmaskSwap": ["binding"],
    "PickHighlight": ["press_count", "marks"],
    "VideoRepick": ["handled"],
    "VideoPlaceButton": ["placements"],
    "VideoPlaceOrder": ["placements"],
    "MoveCube": ["manner"],
    "InsertPeg": ["insertion"],
    "PatternLock": ["grid_route"],
    "RouteStick": ["stick_route"],
    "PickTally": ["pick_place_count", "shown_count"],
}


def test_names_and_orders_are_unique_and_every_state_is_a_frozen_record():
    entries = registry.registered()
    names = [e.cls.name for e in entries]
    assert len(set(names)) == len(names) == 14
    assert len({e.order for e in entries}) == len(entries)
    for e in entries:
        assert dataclasses.is_dataclass(e.cls.State) and e.cls.State.__dataclass_params__.frozen, e.cls.name
        assert set(e.vector) <= set(registry.VECTOR_LAYOUT)
    fields = registry.state_fields()  # raises if one field name has two types
    assert fields["visits"] == "int" and fields["sides_reached"] == "list"


def test_the_vector_layout_is_append_only():
    assert registry.VECTOR_LAYOUT[: len(PUBLISHED_VECTOR)] == PUBLISHED_VECTOR
    assert len(set(registry.VECTOR_LAYOUT)) == len(registry.VECTOR_LAYOUT)


@pytest.mark.parametrize("task", sorted(MODULES_OF))
def test_each_instruction_builds_its_modules_from_the_registry(task):
    from simplearm_gym.memory.episode import load_episode

    first = load_episode(FOLDER / f"{task}.npz")[0]
    memory = SimpleARMMemory()
    memory.reset(first["obs"], [])
    assert [m.name for m in memory.modules] == MODULES_OF[task]
    for m in memory.modules:
        assert isinstance(m.snapshot(), m.State)
        assert m.state() == {f.name: getattr(m.snapshot(), f.name) for f in dataclasses.fields(m.State)}


def test_disabling_a_mechanism_removes_the_modules_it_builds():
    from simplearm_gym.memory.episode import load_episode

    first = load_episode(FOLDER / "ButtonUnmask.npz")[0]
    for disable, left in (
        ((), ["press_count", "binding"]),
        (("count",), ["binding"]),
        (("binding",), ["press_count"]),
        (("count", "binding"), []),
    ):
        memory = SimpleARMMemory(disable=disable)
        memory.reset(first["obs"], [])
        assert [m.name for m in memory.modules] == left, disable


@dataclasses.dataclass(frozen=True)
class _KnockState:
    knocks: int


def test_a_module_registered_in_its_own_file_is_built_and_fills_its_slots():
    """What a new family adds: one class, registered with its state and vector slots; the builder and
    the vector need no other edit."""

    class KnockModule(Module):
        name = "knock_count_test"
        State = _KnockState

        @classmethod
        def from_spec(cls, ctx, spec, disabled):
            return cls(ctx) if spec.family == "bin_fill" else None

        def snapshot(self):
            return _KnockState(2)

        def vector(self, state):
            return {"count_done": 1.0}

    registry.memory_module(order=99, vector=("count_done",))(KnockModule)
    try:
        from simplearm_gym.memory.agent import VECTOR_SIZE, memory_vector
        from simplearm_gym.memory.episode import load_episode

        first = load_episode(FOLDER / "BinFill.npz")[0]
        memory = SimpleARMMemory()
        memory.reset(first["obs"], [])
        assert [m.name for m in memory.modules] == ["deposit_count", "knock_count_test"]
        assert memory.state()["knocks"] == 2
        v = memory_vector(memory, {})
        assert v.shape == (VECTOR_SIZE,) and v[registry.VECTOR_LAYOUT.index("count_done")] == 1.0
    finally:
        del registry.REGISTRY["knock_count_test"]


def test_registration_names_what_is_wrong():
    @dataclasses.dataclass
    class Loose:
        n: int

    def module(name, state):
        return type("M", (Module,), {"name": name, "State": state})

    with pytest.raises(ValueError, match="taken by"):
        registry.memory_module(order=98)(module("binding", _KnockState))
    with pytest.raises(ValueError, match="order 10 is taken"):
        registry.memory_module(order=10)(module("fresh_test", _KnockState))
    with pytest.raises(TypeError, match="frozen dataclass"):
        registry.memory_module(order=97)(module("fresh_test", Loose))
    with pytest.raises(ValueError, match="append them"):
        registry.memory_module(order=96, vector=("no_such_slot",))(module("fresh_test", _KnockState))
    assert "fresh_test" not in registry.REGISTRY


def test_the_fixtures_cover_every_registered_module():
    table = json.loads(ANSWERS.read_text())
    assert sorted(table) == sorted(MODULES_OF)
    assert {n for names in MODULES_OF.values() for n in names} == {e.cls.name for e in registry.registered()}
