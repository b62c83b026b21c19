"""A built model compiled by MuJoCo, from a kept ``mujoco.MjSpec`` where one of its structure is at hand.

Designs that differ only in where their key points are (a study's designs of one mesh topology) have
MJCF texts that differ only in their slots (``model.mjcf.MjcfStructure``): positions, masses,
inertias, damping times and the iteration cap. The first text of a structure is parsed into a spec
and compiled; for the next ones, the spec kept from it gets the new slot values, each parsed from
its text as MuJoCo's XML reader parses it (decimal to the nearest double), and is compiled again.
That skips the XML parse (about a quarter of the compile, docs/performance.md). The model is the
one the text compiles to, byte for byte (test/test_build_reuse.py compares ``mj_saveModel``'s bytes).

A spec is changed in place, so each thread keeps its own (``threading.local``), at most
``KEPT_SPECS_PER_THREAD`` of them, the least recently used dropped. Anything the spec path raises
sends the text to ``MjModel.from_xml_string``, which gives MuJoCo's own answer and message.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Callable

import mujoco

from .mjcf import BuiltModel, MjcfStructure, mjcf_text

KEPT_SPECS_PER_THREAD = 8

_kept = threading.local()


def _vector(text: str) -> list[float]:
    return [float(x) for x in text.split()]


_PARSE: dict[str, Callable[[str], object]] = {"iterations": int, "pos": _vector, "mass": float, "inertia": _vector,
                                              "quat": _vector, "damping": float}


def _targets(spec: mujoco.MjSpec, structure: MjcfStructure) -> list[tuple[object, str, Callable[[str], object]]]:
    """Per slot, (the spec element it sets, the field, how its text reads)."""
    find = {"option": lambda name: spec.option, "body": spec.body, "flex": spec.flex}
    return [(find[kind](name), field, _PARSE[field]) for kind, name, field in structure.slot_fields()]


def compile_built(built: BuiltModel) -> mujoco.MjModel:
    """``MjModel.from_xml_string(built.xml)``, through this thread's kept spec of ``built.structure``
    when it has one. Raises what ``from_xml_string`` raises for a text MuJoCo refuses.

    Only a text that is exactly its structure with its values goes through a spec: one edited after
    the build (``dataclasses.replace(built, xml=...)``) is compiled as the text it is."""
    if built.structure is None or len(built.values) != built.structure.slots \
            or mjcf_text(built.structure, list(built.values)) != built.xml:
        return mujoco.MjModel.from_xml_string(built.xml)
    kept: OrderedDict = getattr(_kept, "specs", None)
    if kept is None:
        kept = _kept.specs = OrderedDict()
    entry = kept.pop(built.structure, None)
    try:
        if entry is None:
            spec = mujoco.MjSpec.from_string(built.xml)
            entry = (spec, _targets(spec, built.structure))
        else:
            for (element, field, parse), text in zip(entry[1], built.values):
                setattr(element, field, parse(text))
        model = entry[0].compile()
    except Exception:  # noqa: BLE001  (whatever the spec made of it, the text decides)
        return mujoco.MjModel.from_xml_string(built.xml)
    kept[built.structure] = entry
    while len(kept) > KEPT_SPECS_PER_THREAD:
        kept.popitem(last=False)
    return model
