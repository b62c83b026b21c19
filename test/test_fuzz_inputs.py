"""Fuzzing the four pattern loaders: near-valid files, mutated, give a pattern or a PatternError, nothing else.

Our own generators start from valid files (the two-panel fold as YAML, FOLD and the authors' JSON; a
square with a diagonal as SVG drawn from random elements, groups and transforms) and mutate them:
values of the wrong type, huge, tiny, NaN and infinite numbers, deep nesting, missing and unknown keys,
duplicated items, YAML aliases and alias bombs, bytes that are not UTF-8 and truncated files. Each
example must load or raise PatternError (from the file loader, and from ``pattern_from_dict`` plus
``validate_pattern`` for the YAML dicts), within the hypothesis deadline and under an address-space
limit, so a hang or a memory blow-up fails the test instead of the machine.

Nothing is filtered: a crash anywhere below the loaders (geometry, panel detection) fails the suite.

Sized for about a minute on a 2-core CI; FUZZ_EXAMPLES=<n> runs n examples per loader instead.
"""

from __future__ import annotations

import copy
import json
import os
import resource
from datetime import timedelta
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from origami_ros.pattern import PatternError, pattern_from_dict  # noqa: E402
from origami_ros.pattern.formats import load_any  # noqa: E402
from origami_ros.pattern.validate import validate_pattern  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TWO_PANEL_YAML = (ROOT / "patterns" / "two_panel_fold.yaml").read_text()
AUTHORS_JSON = (ROOT / "test" / "data" / "authors_gui_design.json").read_text()
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "500"))
# memory one example may take on top of what the test process already maps
MEMORY_HEADROOM_BYTES = 2 * 2**30

# one example takes well under a second; 30 s allows for a CI machine shared many times over (the load
# average here reached 26 on 2 cores) while still failing an input that hangs
FUZZ = settings(max_examples=EXAMPLES, deadline=timedelta(seconds=30), database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much])

# (file, function, exception type) of crashes in code other engineers own; see the module docstring
# --------------------------------------------------------------------------------------------------
# bounds per example
# --------------------------------------------------------------------------------------------------

@pytest.fixture(autouse=True)
def bounded_memory():
    """An address-space limit for the test: an input that blows up memory raises MemoryError, a failure."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    mapped = _mapped_bytes()
    limit = mapped + MEMORY_HEADROOM_BYTES
    if mapped == 0 or (hard != resource.RLIM_INFINITY and limit > hard):
        yield
        return
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _mapped_bytes() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def loads_or_refuses(load: Callable[[], Any], shown: str) -> None:
    """load() returns or raises PatternError with a message; any other exception fails with the input."""
    try:
        load()
    except PatternError as error:
        assert str(error).strip(), "a PatternError with no message"
    except MemoryError:
        pytest.fail(f"input exhausted the memory limit:\n{shown[:2000]}")
    except Exception as error:  # noqa: BLE001 - the point: nothing else may escape
        raise AssertionError(f"{type(error).__name__}: {error}\ninput:\n{shown[:2000]}") from error


def write(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


# --------------------------------------------------------------------------------------------------
# generators
# --------------------------------------------------------------------------------------------------

HUGE_INT = 10 ** 400
odd_numbers = st.sampled_from([0, -1, 1, -0.0, 1e-320, 1e300, -1e300, 1e9, 2**63, HUGE_INT, -HUGE_INT,
                               float("nan"), float("inf"), float("-inf")])
scalars = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True),
                    odd_numbers, st.text(max_size=6), st.sampled_from(["a", "b", "x", "valley", "M", "", "abc"]))


def nested(depth: int) -> Any:
    """Lists nested depth deep: near and past the nesting limit."""
    value: Any = 0
    for _ in range(depth):
        value = [value]
    return value


weird_values = st.one_of(
    scalars,
    st.lists(scalars, max_size=4),
    st.dictionaries(st.text(max_size=4), scalars, max_size=3),
    st.integers(1, 120).map(nested),
)


def _containers(doc: Any, path: tuple = ()) -> list[tuple]:
    """Paths to every dict and list inside doc (doc itself included)."""
    found = []
    if isinstance(doc, (dict, list)):
        found.append(path)
        items = doc.items() if isinstance(doc, dict) else enumerate(doc)
        for key, value in items:
            found.extend(_containers(value, path + (key,)))
    return found


def _at(doc: Any, path: tuple) -> Any:
    for key in path:
        doc = doc[key]
    return doc


def rarely(data: st.DataObject, label: str, one_in: int = 10) -> bool:
    """True about once in one_in draws (hypothesis favours the first of sampled_from, so it comes last)."""
    return data.draw(st.sampled_from([False] * (one_in - 1) + [True]), label=label)


def nudged(data: st.DataObject, value: Any) -> Any:
    """A number moved a little or a lot: keeps the file valid in type, degenerate in geometry."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return value
    try:
        moves = [0, value * 2, -value, value + 1e-12, value * 1e-9, value + 0.05]
    except OverflowError:  # an integer an earlier mutation made too large for a float: integer moves only
        moves = [0, value * 2, -value, value + 1]
    return data.draw(st.sampled_from(moves), label="nudge")


def mutate(data: st.DataObject, doc: Any, rounds: int = 3) -> Any:
    """doc with 1 to rounds mutations, each at a random container: wrong types and odd numbers, deletions,
    unknown keys, duplicates, and geometry nudges (a number moved, an item copied from its sibling)."""
    doc = copy.deepcopy(doc)
    for _ in range(data.draw(st.integers(1, rounds), label="mutations")):
        paths = _containers(doc)
        if not paths:
            break
        target = _at(doc, data.draw(st.sampled_from(paths), label="container"))
        keys = list(target) if isinstance(target, dict) else list(range(len(target)))
        op = data.draw(st.sampled_from(["nudge", "sibling", "replace", "replace", "delete", "add", "duplicate",
                                        "wrap", "stringify"]), label="op")
        if op == "add" or not keys:
            if isinstance(target, dict):
                target[data.draw(st.sampled_from(["extra", "name", "x", "axes", "kind", "timestep"]))] = \
                    data.draw(weird_values)
            else:
                target.append(data.draw(weird_values))
            continue
        key = data.draw(st.sampled_from(keys), label="key")
        if op == "nudge":
            target[key] = nudged(data, target[key])
        elif op == "sibling":
            # e.g. one vertex's coordinates copied onto another's: coincident points, zero-length edges
            target[key] = copy.deepcopy(target[data.draw(st.sampled_from(keys), label="sibling")])
        elif op == "replace":
            target[key] = data.draw(weird_values, label="value")
        elif op == "delete":
            del target[key]
        elif op == "duplicate" and isinstance(target, list):
            target.append(copy.deepcopy(target[key]))
        elif op == "wrap":
            target[key] = [target[key]]
        elif op == "stringify":
            target[key] = str(target[key])[:20]
    return doc


def mangle_bytes(data: st.DataObject, raw: bytes) -> bytes:
    """Byte-level damage after serialising: mostly none, else a bad byte, a truncation or a BOM."""
    how = data.draw(st.sampled_from(["none"] * 12 + ["latin1", "truncate", "bom", "nul"]), label="bytes")
    if how == "none" or not raw:
        return raw
    at = data.draw(st.integers(0, len(raw) - 1), label="at")
    if how == "latin1":
        return raw[:at] + b"\xe9" + raw[at:]
    if how == "truncate":
        return raw[:at]
    if how == "bom":
        return b"\xef\xbb\xbf" + raw
    return raw[:at] + b"\x00" + raw[at:]


def alias_block(data: st.DataObject) -> str:
    """A YAML metadata block of aliases: a few (must load), or levels x fan-out of them (a bomb)."""
    levels = data.draw(st.integers(1, 9), label="alias levels")
    fan = data.draw(st.integers(1, 9), label="alias fan-out")
    lines = ["metadata:", "  l0: &l0 [lol, lol, lol]"]
    lines += [f"  l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * fan)}]" for k in range(1, levels)]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------------
# YAML
# --------------------------------------------------------------------------------------------------

TWO_PANEL = yaml.safe_load(TWO_PANEL_YAML)


@FUZZ
@given(data=st.data())
def test_yaml_loader(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    doc = mutate(data, TWO_PANEL)
    aliases = rarely(data, "aliases", 5)
    if aliases and isinstance(doc, dict):
        doc.pop("metadata", None)
    text = yaml.safe_dump(doc, sort_keys=False)
    if aliases:
        text = alias_block(data) + text
    raw = mangle_bytes(data, text.encode("utf-8"))
    path = write(tmp_path_factory.mktemp("yaml"), "fuzz.yaml", raw)
    loads_or_refuses(lambda: load_any(path), raw.decode("utf-8", "replace"))


@FUZZ
@given(data=st.data())
def test_yaml_dict_and_validation(data: st.DataObject) -> None:
    doc = mutate(data, TWO_PANEL)

    def build_then_validate() -> None:
        validate_pattern(pattern_from_dict(doc, "fuzz.yaml", check=False))

    loads_or_refuses(build_then_validate, repr(doc))


# --------------------------------------------------------------------------------------------------
# FOLD
# --------------------------------------------------------------------------------------------------

SQUARE_FOLD = {"file_spec": 1.2, "frame_classes": ["creasePattern"], "frame_unit": "unit",
               "vertices_coords": [[0, 0], [1, 0], [1, 1], [0, 1]],
               "edges_vertices": [[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]],
               "edges_assignment": ["B", "B", "B", "B", "V"], "edges_foldAngle": [0, 0, 0, 0, 90],
               "faces_vertices": [[0, 1, 2], [0, 2, 3]]}


def _our_fold() -> dict:
    from origami_ros.pattern.fold import pattern_to_fold
    from origami_ros.pattern.yaml_io import pattern_from_dict as from_dict

    return json.loads(json.dumps(pattern_to_fold(from_dict(TWO_PANEL))))


@FUZZ
@given(data=st.data())
def test_fold_loader(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    base = SQUARE_FOLD if data.draw(st.booleans(), label="plain") else _our_fold()
    doc = mutate(data, base)
    if rarely(data, "3d", 4) and isinstance(doc.get("vertices_coords"), list):
        doc["vertices_coords"] = [list(c) + [data.draw(st.sampled_from([0, 0, 1e-12, 1]))]
                                  if isinstance(c, list) else c for c in doc.get("vertices_coords") or []]
    text = json.dumps(doc, allow_nan=True)
    if rarely(data, "deep"):
        text = '{"x": ' + "[" * 5000 + "]" * 5000 + "," + text[1:]
    raw = mangle_bytes(data, text.encode("utf-8"))
    path = write(tmp_path_factory.mktemp("fold"), "fuzz.fold", raw)
    loads_or_refuses(lambda: load_any(path), raw.decode("utf-8", "replace"))


# --------------------------------------------------------------------------------------------------
# authors' JSON
# --------------------------------------------------------------------------------------------------

AUTHORS = json.loads(AUTHORS_JSON)


@FUZZ
@given(data=st.data())
def test_authors_json_loader(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    doc = mutate(data, AUTHORS)
    raw = mangle_bytes(data, json.dumps(doc, allow_nan=True).encode("utf-8"))
    path = write(tmp_path_factory.mktemp("authors"), "fuzz.json", raw)
    loads_or_refuses(lambda: load_any(path), raw.decode("utf-8", "replace"))


# --------------------------------------------------------------------------------------------------
# SVG: a square with a diagonal, drawn from random elements, groups, transforms and styles
# --------------------------------------------------------------------------------------------------

SQUARE = [((0, 0), (10, 0), "#000"), ((10, 0), (10, 10), "#000"), ((10, 10), (0, 10), "#000"),
          ((0, 10), (0, 0), "#000"), ((0, 0), (10, 10), "#f00")]
odd_svg_numbers = st.sampled_from(["1e999", "-1e999", "nan", "inf", "1e300", "-0", "abc", "", "1e-320", "3."])


def svg_number(data: st.DataObject, value: float) -> str:
    if rarely(data, "odd number", 60):
        return data.draw(odd_svg_numbers)
    return repr(float(value))


def svg_transform(data: st.DataObject) -> str:
    # drawn for every element and group, so anything odd must be rare per draw
    if rarely(data, "junk transform", 40):
        kind = "junk"
    else:
        kind = data.draw(st.sampled_from(["", "", "", "", "", "translate", "scale", "rotate", "matrix", "skewX"]))
    if not kind:
        return ""
    if kind == "junk":
        return data.draw(st.sampled_from(['transform="scale(1e300)"', 'transform="rotate("', 'transform="x(1)"',
                                          'transform="scale(0)"', 'transform="matrix(1 0 0 1 0)"']))
    count = {"translate": 2, "scale": 1, "rotate": 1, "matrix": 6, "skewX": 1}[kind]
    args = " ".join(svg_number(data, v) for v in ([1, 0, 0, 1, 0, 0] if kind == "matrix" else [1] * count))
    return f'transform="{kind}({args})"'


def svg_element(data: st.DataObject, start: tuple, end: tuple, colour: str) -> str:
    (x1, y1), (x2, y2) = start, end
    if rarely(data, "odd style", 20):
        style = data.draw(st.sampled_from(['class="c"', f'stroke="{colour}" stroke-opacity="{data.draw(odd_svg_numbers)}"',
                                           f'stroke="{colour}" display="none"', 'stroke="#808080"']))
    else:
        style = data.draw(st.sampled_from([f'stroke="{colour}"', f'style="stroke:{colour}"',
                                           f'stroke="{colour}" opacity="0.5"']))
    kind = "circle" if rarely(data, "curved", 30) else \
        data.draw(st.sampled_from(["line", "polyline", "path", "path-rel"]), label="element")
    n = lambda v: svg_number(data, v)  # noqa: E731
    if kind == "line":
        shape = f'<line x1="{n(x1)}" y1="{n(y1)}" x2="{n(x2)}" y2="{n(y2)}"'
    elif kind == "polyline":
        shape = f'<polyline points="{n(x1)},{n(y1)} {n(x2)},{n(y2)}"'
    elif kind == "path":
        shape = f'<path d="M {n(x1)} {n(y1)} L {n(x2)} {n(y2)}"'
    elif kind == "path-rel":
        shape = f'<path d="m {n(x1)} {n(y1)} l {n(x2 - x1)} {n(y2 - y1)}"'
    else:
        shape = f'<circle cx="{n(x1)}" cy="{n(y1)}" r="1"'
    return f"{shape} {style} {svg_transform(data)}/>"


@FUZZ
@given(data=st.data())
def test_svg_loader(tmp_path_factory: pytest.TempPathFactory, data: st.DataObject) -> None:
    body = []
    for start, end, colour in SQUARE:
        element = svg_element(data, start, end, colour)
        for _ in range(data.draw(st.integers(0, 3), label="groups")):
            element = f"<g {svg_transform(data)}>{element}</g>"
        body.append(element)
    inner = "".join(body)
    depth = data.draw(st.sampled_from([63, 200]), label="nesting") if rarely(data, "deep", 8) else 0
    inner = "<g>" * depth + inner + "</g>" * depth
    head = data.draw(st.sampled_from(['<style>.c{stroke:#000}</style>', '<!DOCTYPE svg [<!ENTITY a "b">]>']),
                     label="head") if rarely(data, "head", 8) else ""
    prolog, style = (head, "") if head.startswith("<!") else ("", head)
    width = data.draw(st.sampled_from(['', 'width="100mm" viewBox="0 0 10 10"', 'width="1e999mm" viewBox="0 0 10 10"',
                                       'width="10cm" viewBox="0 0 nan 10"']))
    text = f'{prolog}<svg xmlns="http://www.w3.org/2000/svg" {width}>{style}{inner}</svg>'
    raw = mangle_bytes(data, text.encode("utf-8"))
    path = write(tmp_path_factory.mktemp("svg"), "fuzz.svg", raw)
    loads_or_refuses(lambda: load_any(path), raw.decode("utf-8", "replace"))
