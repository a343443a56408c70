"""The memory modules, registered in one place.

A module class says, in its own file, everything the memory needs to know about it::

    @memory_module(order=15, vector=("count_progress", "count_done"))
    class KnockModule(Module):
        name = "knock_count"              # unique: traces and records name it
        State = KnockState                # a frozen dataclass: what ``snapshot()`` returns

        @classmethod
        def from_spec(cls, ctx, spec, disabled):
            ...                           # an instance when the specification asks for it, else None

:func:`build_modules` is then a loop over the registry, in ``order`` (which is also the order in
which the modules read a proposal: an earlier module's rewrite is what a later one sees), and
``memory_vector`` (``memory/agent.py``) fills each module's registered slots at their fixed places.

The vector's layout is append-only: :data:`VECTOR_LAYOUT` lists every slot ever given a meaning, in
the order they were added.  A new family or module adds its slots at the end, so that a policy trained
on the earlier vector still finds each old slot where it was.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

#: the memory vector's slots, append-only (``tests/test_module_registry.py`` holds the published prefix)
VECTOR_LAYOUT: tuple[str, ...] = (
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
    "family:tally",
    "shown_count_final",
)


@dataclass(frozen=True)
class ModuleEntry:
    cls: type
    order: int
    vector: tuple[str, ...]


#: module name -> its entry, filled by :func:`memory_module` as the module files are imported
REGISTRY: dict[str, ModuleEntry] = {}


def memory_module(*, order: int, vector: tuple[str, ...] = ()) -> Callable[[type], type]:
    """Register a :class:`~simplearm_gym.memory.modules.Module` subclass.

    ``order``: where it is built and reads among the others (unique); ``vector``: the memory-vector
    slots its :meth:`vector` fills (names from :data:`VECTOR_LAYOUT`).
    """

    def register(cls: type) -> type:
        name = getattr(cls, "name", "")
        if not name:
            raise ValueError(f"{cls.__name__} has no name")
        if name in REGISTRY and REGISTRY[name].cls.__qualname__ != cls.__qualname__:
            raise ValueError(f"module name {name!r} is taken by {REGISTRY[name].cls.__name__}")
        taken = {e.order: n for n, e in REGISTRY.items() if n != name}
        if order in taken:
            raise ValueError(f"{cls.__name__}: order {order} is taken by {taken[order]!r}")
        state = getattr(cls, "State", None)
        if state is None or not dataclasses.is_dataclass(state) or not state.__dataclass_params__.frozen:
            raise TypeError(f"{cls.__name__}.State must be a frozen dataclass (what snapshot() returns)")
        unknown = [s for s in vector if s not in VECTOR_LAYOUT]
        if unknown:
            raise ValueError(f"{cls.__name__}: vector slots {unknown} are not in VECTOR_LAYOUT; append them there")
        REGISTRY[name] = ModuleEntry(cls, order, tuple(vector))
        return cls

    return register


def registered() -> list[ModuleEntry]:
    """Every registered module, in build and reading order (the module files imported first)."""
    from . import imitation, manner, modules, reference, tally  # noqa: F401  (they register on import)

    return sorted(REGISTRY.values(), key=lambda e: e.order)


def build_modules(ctx, spec, disabled: frozenset) -> list:
    """The modules the specification asks for: each registered class's ``from_spec``, in order; then
    each module may find the others it works with (``link``)."""
    mods = [m for entry in registered() if (m := entry.cls.from_spec(ctx, spec, disabled)) is not None]
    for m in mods:
        m.link(mods)
    return mods


def state_fields() -> dict[str, str]:
    """Every state field any module reports, with its annotated type (as written); a field name has one
    type across modules (``target`` is every counter's goal, ``placements`` a count wherever it appears)."""
    out: dict[str, tuple[str, str]] = {}
    for entry in registered():
        for f in dataclasses.fields(entry.cls.State):
            if f.name in out and out[f.name][1] != str(f.type):
                raise TypeError(
                    f"state field {f.name!r} is {out[f.name][1]} in {out[f.name][0]} but {f.type} in {entry.cls.name}"
                )
            out[f.name] = (entry.cls.name, str(f.type))
    return {k: v[1] for k, v in out.items()}
