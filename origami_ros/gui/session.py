"""The editor's state and every edit on it, with no HTTP: the server is a thin shell around this.

The document is the pattern file's own mapping (what ``pattern_to_dict`` writes and
``pattern_from_dict`` reads), so opening and saving are lossless. The sheet (key points, lines,
panels, objects) is edited item by item; every other section (motors, actuators, profile, merges,
material, creases, task, effects, simulation) is set whole by ``set_section``. Every edit keeps the
document consistent: lines join existing key points, no line is drawn twice, deleting a key point
deletes what refers to it, names stay unique. Whether the pattern builds is a separate question,
answered by ``EditorSession.view`` with the very problems ``origami build`` reports.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import math
import re
import tempfile
import threading
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..pattern.geometry import SAME_POINT_M, points_in_polygon
from ..pattern.panels import build_graph, check_explicit_panels, check_lines, detect_panels
from ..pattern.errors import PatternError, Problem
from ..pattern.types import AXES, Actuator, CreasePattern, Keyframe, PanelSpec
from ..pattern.validate import NAME_CHARACTERS, is_safe_name, validate_pattern
from ..pattern.yaml_io import FORMAT, dump_pattern, load_pattern, pattern_from_dict, pattern_to_dict

# Coordinates from the page are rounded to this many decimals of a metre (1 nm), so a snapped
# 57 * 0.01 = 0.5700000000000001 is stored as the 0.57 the user sees.
COORD_DECIMALS = 9
MAX_UNDO = 200
LINE_STYLES = ("boundary", "mountain", "valley", "unassigned")
DEFAULT_SPHERE = {"size": [0.01], "mass": 0.001, "friction": 0.8}
DEFAULT_BOX = {"size": [0.01, 0.01, 0.01], "mass": 0.002, "friction": 0.8}
DEFAULT_ACTUATOR_RANGE = [0.0, 0.05]
# The sections the page edits whole, and their shape in the file: a list of named entries, groups of
# key point names, or one mapping.
SECTION_SHAPES = {"motors": "list", "actuators": "list", "objects": "list", "profile": "list", "merge": "groups",
                  "material": "mapping", "creases": "mapping", "task": "mapping", "effects": "mapping",
                  "simulation": "mapping"}
NAMED_SECTIONS = ("motors", "actuators", "objects")
PROFILE_PRESETS = ("catapult_throw",)


class EditError(ValueError):
    """An edit the editor refuses, because it would make the document inconsistent; says why."""


class PathRefused(EditError):
    """A path the editor will not read or write: outside its root, hidden, or a file that is not ours."""


# Files read to decide whether an existing file may be overwritten: beyond this, it is not ours.
MAX_CHECKED_FILE = 20 * 1024 * 1024
# A longer path from the page is no pattern's, and an error naming it would not be one line to read.
MAX_PATH_CHARS = 1024
_MJCF_ROOT = re.compile(rb"<mujoco[\s>/]")
_IMPORT_KINDS = {".fold": "FOLD", ".svg": "SVG", ".json": "authors' JSON"}


def _page_path(path: str | Path | None, action: str, example: str) -> str:
    """A path from the page, stripped; EditError where it is empty, too long or holds a NUL."""
    given = str(path or "").strip()
    if not given:
        raise EditError(f"give a file name to {action}, e.g. {example}")
    if len(given) > MAX_PATH_CHARS:
        raise EditError(f"{action} {given[:60]}...: a path of over {MAX_PATH_CHARS} characters")
    if "\0" in given:
        raise EditError(f"{action} {given!r}: a path may not contain a NUL character")
    return given


@contextlib.contextmanager
def _disk_errors(action: str, given: str):
    """An OSError while looking at or writing a path from the page becomes a one-line EditError naming it."""
    try:
        yield
    except OSError as error:
        raise EditError(f"{action} {given}: {error.strerror or type(error).__name__}") from None


def _builtin_example(given: str) -> Path | None:
    """The built-in example a bare name (``catapult`` or ``catapult.yaml``) means, if there is one."""
    from ..resources import patterns_dir

    name = Path(given)
    if name.parent != Path(".") or name.suffix.lower() not in ("", ".yaml"):
        return None
    candidate = patterns_dir() / f"{name.stem}.yaml"
    return candidate if candidate.is_file() else None


def _is_pattern_file(path: Path) -> bool:
    """Whether an existing file is one of our pattern files (a YAML mapping with our ``format``)."""
    import yaml

    try:
        if not path.is_file() or path.stat().st_size > MAX_CHECKED_FILE:
            return False
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and data.get("format") == FORMAT


def _is_mjcf_file(path: Path) -> bool:
    """Whether an existing file is an MJCF model (its first element is <mujoco>)."""
    try:
        with path.open("rb") as file:
            head = file.read(64 * 1024)
    except OSError:
        return False
    return bool(_MJCF_ROOT.search(head))


def _not_a_pattern(path: Path) -> str:
    """Why a YAML file is no pattern, in general terms: nothing of its content is quoted."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "not a readable UTF-8 text file"
    except yaml.YAMLError:
        return "not valid YAML"
    if not isinstance(data, dict):
        return "not a YAML mapping, so not a pattern file"
    if data.get("format") != FORMAT:
        return f"not an origami_ros pattern file (it lacks 'format: {FORMAT}')"
    return "a pattern file whose sections do not parse (wrong keys or types)"


def _not_importable(path: Path) -> str:
    """Why a FOLD/SVG file cannot be imported, in general terms: nothing of its content is quoted."""
    kind = _IMPORT_KINDS.get(path.suffix.lower())
    return f"not a {kind} crease pattern the editor can read" if kind else \
        f"not a format the editor reads (suffix '{path.suffix}')"


def empty_document(name: str = "untitled") -> dict:
    """A new, empty pattern document."""
    return {"format": FORMAT, "name": name, "key_points": [], "lines": [], "panels": []}


def _shown(value: Any, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, so a refusal stays one short line."""
    text = repr(value) if not isinstance(value, int) or abs(value) < 10 ** limit else f"an integer of {len(str(abs(value)))} digits"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _coord(value: Any, what: str) -> float:
    """A finite coordinate in metres from the page, rounded to COORD_DECIMALS."""
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int too large for a float
        raise EditError(f"{what}: expected a number in metres, got {_shown(value)}") from None
    if not math.isfinite(x):
        raise EditError(f"{what}: expected a finite number, got {_shown(value)}")
    if abs(x) > 5.0:
        raise EditError(f"{what}: {x} m is implausibly large (lengths are in metres)")
    x = round(x, COORD_DECIMALS)
    return 0.0 if x == 0 else x


def _number(value: Any, what: str, *, positive: bool = False, non_negative: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int too large for a float
        raise EditError(f"{what}: expected a number, got {_shown(value)}") from None
    if not math.isfinite(x):
        raise EditError(f"{what}: expected a finite number, got {_shown(value)}")
    if positive and x <= 0:
        raise EditError(f"{what}: must be positive, got {x:g}")
    if non_negative and x < 0:
        raise EditError(f"{what}: must not be negative, got {x:g}")
    return x






def _check_name(name: Any, what: str) -> str:
    if not isinstance(name, str) or not name.strip():
        raise EditError(f"{what}: a name may not be empty")
    name = name.strip()
    if not is_safe_name(name):
        raise EditError(f"{what}: '{name}' may use only {NAME_CHARACTERS}")
    return name


def _letters(n: int) -> str:
    """0 -> a, 25 -> z, 26 -> aa, ..."""
    out = ""
    n += 1
    while n:
        n, r = divmod(n - 1, 26)
        out = chr(ord("a") + r) + out
    return out


def _fresh(taken: set[str], make: Callable[[int], str]) -> str:
    i = 0
    while make(i) in taken:
        i += 1
    return make(i)


# ---------------------------------------------------------------------------------------------
# Problems -> the items they are about (``Problem.refs``), so the page can highlight them where they are
_REF_LISTS = {"line": "lines", "key_point": "key_points", "panel": "panels", "object": "objects",
              "actuator": "actuators", "motor": "motors"}


def describe_problem(problem: Problem) -> dict:
    """A problem as JSON for the page: its text exactly as the CLI prints it, and the items it is about."""
    named: dict[str, set] = {key: set() for key in _REF_LISTS.values()}
    for kind, name in problem.refs:
        if kind in _REF_LISTS:
            named[_REF_LISTS[kind]].add(name)
    return {
        "where": problem.where, "what": problem.what, "text": str(problem),
        **{key: sorted(names) for key, names in named.items()},
        "at": list(problem.at) if problem.at is not None else None,
    }


def _interior_point(polygon: np.ndarray) -> tuple[float, float]:
    """A point strictly inside a simple polygon (N, 2): its centroid if inside, else an ear's centroid."""
    c = polygon.mean(axis=0)
    if points_in_polygon(c[None], polygon)[0]:
        return float(c[0]), float(c[1])
    n = len(polygon)
    for k in range(n):
        tri = polygon[[k - 1, k, (k + 1) % n]]
        p = tri.mean(axis=0)
        if points_in_polygon(p[None], polygon)[0]:
            return float(p[0]), float(p[1])
    return float(c[0]), float(c[1])


@dataclasses.dataclass
class CheckResult:
    """What the page shows about the current document.

    problems: every problem, as ``describe_problem`` dicts, CLI wording. regions: per panel, its
    detected region as key-point names and flat coordinates (None when it has none).
    """

    problems: list[dict]
    regions: dict[str, dict | None]
    valid: bool


def check_document(doc: dict) -> CheckResult:
    """Validate a document the way ``origami build`` does, and detect each panel's region.

    The command line stops at the first stage with problems (references, then lines, then panels);
    the editor runs the later stages too where they can run, so a crossing line shows while the
    pattern still has no panels. Every message comes from the same functions, word for word.
    """
    problems: list[Problem] = []
    pattern: CreasePattern | None = None
    try:
        pattern = pattern_from_dict(doc, check=False)
    except PatternError as error:
        problems.extend(error.problems)
    regions: dict[str, dict | None] = {}
    valid = False
    if pattern is not None:
        try:
            validate_pattern(pattern)
            valid = True
        except PatternError as error:
            problems.extend(error.problems)
        if not valid:
            problems.extend(_later_stages(pattern))
        regions = _regions(pattern)
    seen: set[str] = set()
    unique = []
    for p in problems:
        if str(p) not in seen:
            seen.add(str(p))
            unique.append(p)
    return CheckResult([describe_problem(p) for p in unique], regions, valid and not unique)


def _lines_ok(pattern: CreasePattern) -> bool:
    known = set(pattern.key_point_names)
    return bool(pattern.lines) and all(ln.start in known and ln.end in known and ln.start != ln.end
                                       for ln in pattern.lines) and len(known) == len(pattern.key_points)


def _later_stages(pattern: CreasePattern) -> list[Problem]:
    """Line and panel problems of a pattern whose earlier stage failed, where they can be computed."""
    if not _lines_ok(pattern):
        return []
    found = check_explicit_panels(pattern) + check_lines(pattern)
    if found or not pattern.panels:
        return found
    try:
        detect_panels(pattern)
    except PatternError as error:
        found.extend(error.problems)
    return found


def _crossing_free(pattern: CreasePattern) -> bool:
    return _lines_ok(pattern) and not any("crosses" in p.what or "overlaps" in p.what or "T-junction" in p.what
                                          for p in check_lines(pattern))


def _regions(pattern: CreasePattern) -> dict[str, dict | None]:
    """Each panel's region by the core's detection, also for a region that borders no crease.

    Faces do not depend on line kinds, so a region is looked up in a copy whose lines are all
    creases: that finds the region of a panel the real detection rejects for having no crease.
    """
    out: dict[str, dict | None] = {p.name: None for p in pattern.panels}
    if not pattern.panels or not _crossing_free(pattern):
        return out
    as_creases = dataclasses.replace(
        pattern, lines=tuple(dataclasses.replace(ln, kind="crease") for ln in pattern.lines))
    graph = build_graph(as_creases)
    for spec in pattern.panels:
        try:
            (panel,) = detect_panels(dataclasses.replace(as_creases, panels=(spec,)), graph)
        except (PatternError, ValueError, KeyError):
            continue
        names = [pattern.key_points[k].name for k in panel.cycle]
        out[spec.name] = {"key_points": names,
                          "points": [list(pattern.key_points[k].flat) for k in panel.cycle],
                          "area": panel.area}
    return out


# ---------------------------------------------------------------------------------------------
class EditorSession:
    """One editor: the document, its undo and redo history, and the file it came from.

    Every public edit method either changes the document (recording an undo step) and returns a
    short notice, or raises EditError and leaves it unchanged. Thread-safe: one lock guards it.
    """

    def __init__(self, doc: dict | None = None, path: str | None = None, root: str | Path | None = None):
        self.doc: dict = doc if doc is not None else empty_document()
        self.path = path
        self.root = Path.cwd() if root is None else root
        self.undo_stack: list[dict] = []
        self.redo_stack: list[dict] = []
        self.lock = threading.RLock()

    # --- files ---------------------------------------------------------------------------
    # open, save and export take paths from the page, so they stay inside ``root`` (the folder the
    # editor was started in): a page that gets to drive the editor must not read or overwrite the
    # rest of the disk. Only ``from_file`` (the command line's own argument) reads from anywhere.
    @property
    def root(self) -> Path:
        """The folder open, save and export are confined to; resolved, symlinks included."""
        return self._root

    @root.setter
    def root(self, folder: str | Path) -> None:
        resolved = Path(folder).resolve()
        if not resolved.is_dir():
            raise EditError(f"{folder}: the editor's root must be an existing folder")
        self._root = resolved

    def _inside_root(self, given: str, action: str) -> Path:
        """``given`` (relative to the root, or absolute) resolved; PathRefused unless it lies inside the root."""
        candidate = Path(given)
        resolved = (candidate if candidate.is_absolute() else self.root / candidate).resolve()
        if not resolved.is_relative_to(self.root):
            raise PathRefused(f"{action} {given}: outside the editor's folder {self.root} "
                              f"(start the editor with --root to work elsewhere)")
        return resolved

    def _writable(self, given: str, action: str, suffixes: tuple[str, ...], ours: Callable[[Path], bool],
                  kind: str) -> Path:
        """The resolved target of a save or export, refused where it would clobber what is not ours."""
        target = self._inside_root(given, action)
        if target.is_dir():
            raise EditError(f"{action} {given}: is a folder; give a file name in it")
        if target.suffix.lower() not in suffixes:
            raise EditError(f"{action} writes {kind}: use a {suffixes[0]} name, not '{target.name}'")
        # hidden files and folders are tool configuration (.github/, .gitlab-ci.yml), never a pattern
        hidden = [part for part in target.relative_to(self.root).parts if part.startswith(".")]
        if hidden:
            raise PathRefused(f"{action} {given}: refusing to write into the hidden '{hidden[0]}'")
        if target.exists() and not ours(target):
            raise PathRefused(f"{action} {given}: the file exists and is not {kind}; refusing to overwrite it")
        return target

    @classmethod
    def from_file(cls, path: str | Path, root: str | Path | None = None) -> "EditorSession":
        """A session on the file or built-in example the command line names (read from anywhere)."""
        from ..resources import resolve_pattern

        session = cls(root=root)
        resolved = resolve_pattern(str(path))
        if not Path(resolved).is_file():
            raise EditError(f"{path}: no such file")
        session._load(Path(resolved), shown=str(resolved), echo_content=True)
        session.undo_stack.clear()
        return session

    def open(self, path: str | Path) -> str:
        """Open a file inside the root, or a built-in example by name (``catapult``); undoable.

        Errors name the file and say what is wrong in general terms, never what it contains.
        """
        given = _page_path(path, "open", "my_pattern.yaml, or pick an example")
        with _disk_errors("open", given):
            target = self._inside_root(given, "open")
            if not target.is_file():
                target = _builtin_example(given)
                if target is None:
                    raise EditError(f"open {given}: no such file in {self.root}")
        return self._load(target, shown=given, echo_content=False)

    def _load(self, path: Path, *, shown: str, echo_content: bool) -> str:
        """Read a pattern file (YAML, or FOLD/SVG through ``formats.load_any``) into the document.

        echo_content: whether errors may quote the file (its problems, a parser's message); only for
        text the page itself sent or a file the command line named, never for a path from the page.
        """
        from ..pattern.formats import load_any

        name = path.name
        notice = f"opened {shown}"
        try:
            pattern = load_any(path)
            doc = pattern_to_dict(pattern)
        except PatternError as error:
            if path.suffix.lower() not in (".yaml", ".yml"):
                raise EditError(f"cannot import {name}: {error if echo_content else _not_importable(path)}") from None
            try:  # a YAML file that parses but does not build: open it to fix it
                doc = pattern_to_dict(load_pattern(path, check=False))
            except PatternError:
                raise EditError(f"cannot open {name}: {error if echo_content else _not_a_pattern(path)}") from None
            notice += f" ({len(error.problems)} problem(s) to fix)"
        except OSError as error:
            raise EditError(f"cannot read {name}: {error.strerror or type(error).__name__}") from None
        except (NotImplementedError, ValueError) as error:
            raise EditError(f"cannot import {name}: {error if echo_content else _not_importable(path)}") from None
        with self.lock:
            self._record()
            self.doc = doc
            self.path = str(path)
        return notice

    def open_listed(self, path: Path, shown: str) -> str:
        """Open a file from the editor's own list (the start page's examples and library), wherever it lies.

        The document then has no file: Save asks where to write it, so an example or a library's
        file is never overwritten by accident.
        """
        with _disk_errors("open", shown):
            notice = self._load(Path(path), shown=shown, echo_content=True)
        self.path = None
        return notice

    def open_text(self, filename: str, text: str) -> str:
        """Open an uploaded file's content; the suffix of ``filename`` picks the format."""
        name = re.sub(r"[^A-Za-z0-9_.\-]", "_", Path(filename).name) or "upload.yaml"
        if not Path(name).suffix:
            name += ".yaml"
        with tempfile.TemporaryDirectory() as tmp:
            tmp_path = Path(tmp) / name
            try:
                tmp_path.write_text(text, encoding="utf-8")
            except UnicodeEncodeError:
                raise EditError(f"cannot open {name}: the uploaded text is not valid Unicode") from None
            path_before = self.path
            try:
                # the page sent this text itself, so its problems may be quoted back to it
                notice = self._load(tmp_path, shown=name, echo_content=True)
                self.path = None
            except EditError as error:
                self.path = path_before
                raise EditError(str(error).replace(str(tmp_path), name)) from None
        return notice.replace(str(tmp_path), name)

    def pattern(self, *, check: bool = False) -> CreasePattern:
        """The document as a pattern; raises PatternError when it does not parse (or build, with check)."""
        with self.lock:
            return pattern_from_dict(copy.deepcopy(self.doc), check=check)

    def yaml_text(self) -> str:
        """The file ``save`` writes: exactly ``dump_pattern`` of the document's pattern."""
        return dump_pattern(self.pattern())

    def save(self, path: str | Path | None = None) -> str:
        """Write the YAML file inside the root; a pattern that does not build yet is saved too, and says so.

        Overwrites only our own pattern files, so a mistyped or hostile path cannot clobber a ROS config.
        """
        given = _page_path(path or self.path, "save", "my_pattern.yaml")
        with _disk_errors("save", given):
            target = self._writable(given, "save", (".yaml", ".yml"), _is_pattern_file, "an origami_ros pattern")
            text = self.yaml_text()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text)
        self.path = str(target)
        problems = self.check().problems
        return f"saved {given}" + (f" ({len(problems)} problem(s) still to fix)" if problems else "")

    def mjcf(self) -> str:
        """The MJCF of the pattern (``origami build``); raises PatternError when it does not build."""
        from ..model.mjcf import build_model

        return build_model(self.pattern(check=True)).xml

    def export_mjcf(self, path: str | Path) -> str:
        """Write the MJCF inside the root; overwrites only MJCF files (never a package.xml)."""
        given = _page_path(path, "export", "model.xml")
        with _disk_errors("export", given):
            target = self._writable(given, "export", (".xml",), _is_mjcf_file, "an MJCF model")
            xml = self.mjcf()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(xml)
        return f"exported MJCF to {given}"

    # --- history -------------------------------------------------------------------------
    def _record(self) -> None:
        self.undo_stack.append(copy.deepcopy(self.doc))
        del self.undo_stack[:-MAX_UNDO]
        self.redo_stack.clear()

    def _travel(self, source: list, target: list, empty: str, done: str) -> str:
        """Move one step through history: the current doc goes to ``target``, ``source`` gives the next."""
        with self.lock:
            if not source:
                raise EditError(empty)
            target.append(self.doc)
            self.doc = source.pop()
            return done

    def undo(self) -> str:
        return self._travel(self.undo_stack, self.redo_stack, "nothing to undo", "undone")

    def redo(self) -> str:
        return self._travel(self.redo_stack, self.undo_stack, "nothing to redo", "redone")

    def apply(self, op: str, args: dict) -> str:
        """Run one edit by name (the page's commands); undo/redo included. Returns a notice."""
        method = _COMMANDS.get(op)
        if method is None:
            raise EditError(f"unknown command '{op}'")
        if op in ("undo", "redo"):
            return method(self)
        with self.lock:
            before = copy.deepcopy(self.doc)
            try:
                notice = method(self, **args)
            except TypeError as error:
                self.doc = before
                raise EditError(f"{op}: bad arguments ({error})") from None
            except EditError:
                self.doc = before
                raise
            except BaseException:
                # a bug inside an edit must not leave half of it applied: the document stays as it was
                self.doc = before
                raise
            if self.doc != before:
                self.undo_stack.append(before)
                del self.undo_stack[:-MAX_UNDO]
                self.redo_stack.clear()
            return notice

    # --- lookups -------------------------------------------------------------------------
    def _section(self, key: str) -> list:
        return self.doc.setdefault(key, [])

    def _kp(self, name: str) -> dict:
        for kp in self.doc.get("key_points", []):
            if kp["name"] == name:
                return kp
        raise EditError(f"there is no key point '{name}'")

    def _named(self, section: str, name: str, what: str) -> dict:
        for item in self.doc.get(section, []):
            if item.get("name") == name:
                return item
        raise EditError(f"there is no {what} '{name}'")

    def _line(self, index: Any) -> dict:
        lines = self.doc.get("lines", [])
        if not isinstance(index, int) or not 0 <= index < len(lines):
            raise EditError(f"there is no line {index!r}")
        return lines[index]

    def _kp_at(self, x: float, y: float, exclude: str | None = None) -> dict | None:
        for kp in self.doc.get("key_points", []):
            if kp["name"] != exclude and math.hypot(kp["x"] - x, kp["y"] - y) < SAME_POINT_M:
                return kp
        return None

    # --- key points ----------------------------------------------------------------------
    def add_key_point(self, x: Any, y: Any, name: str | None = None, axes: list[str] | None = None) -> str:
        x, y = _coord(x, "x"), _coord(y, "y")
        taken = {kp["name"] for kp in self.doc.get("key_points", [])}
        name = _fresh(taken, _letters) if name is None else _check_name(name, "key point name")
        if name in taken:
            raise EditError(f"a key point named '{name}' already exists")
        other = self._kp_at(x, y)
        if other is not None:
            raise EditError(f"key point '{other['name']}' is already at ({x:g}, {y:g})")
        axes = self._axes(axes if axes is not None else list(AXES))
        self._section("key_points").append({"name": name, "x": x, "y": y, "axes": axes})
        return f"added key point {name} at ({x:g}, {y:g})"

    @staticmethod
    def _axes(axes: Any) -> list[str]:
        if isinstance(axes, str):
            axes = list(axes)
        if not isinstance(axes, list) or any(a not in AXES for a in axes):
            raise EditError(f"axes must be any of x, y, z, got {axes!r}")
        return [a for a in AXES if a in axes]

    def move_key_point(self, name: str, x: Any, y: Any) -> str:
        kp = self._kp(name)
        x, y = _coord(x, "x"), _coord(y, "y")
        other = self._kp_at(x, y, exclude=name)
        if other is not None:
            raise EditError(f"key point '{other['name']}' is already at ({x:g}, {y:g}); use 'merge' to join "
                            "key points")
        dx, dy = x - kp["x"], y - kp["y"]
        old_regions = check_document(self.doc).regions
        kp["x"], kp["y"] = x, y
        if "position" in kp:  # a pre-folded start moves with its flat point
            kp["position"] = [round(kp["position"][0] + dx, COORD_DECIMALS),
                              round(kp["position"][1] + dy, COORD_DECIMALS), kp["position"][2]]
        self._reseat_seeds(old_regions, name)
        return f"moved key point {name} to ({x:g}, {y:g})"

    def _reseat_seeds(self, old_regions: dict[str, dict | None], moved: str) -> None:
        """Keep each seeded panel on its region when a corner moves and the seed would fall out."""
        by_name = {kp["name"]: (kp["x"], kp["y"]) for kp in self.doc.get("key_points", [])}
        for panel in self.doc.get("panels", []):
            region = old_regions.get(panel["name"])
            if "seed" not in panel or not region or moved not in region["key_points"]:
                continue
            polygon = np.array([by_name[k] for k in region["key_points"] if k in by_name], dtype=float)
            if len(polygon) < 3 or points_in_polygon(np.array([panel["seed"]], dtype=float), polygon)[0]:
                continue
            sx, sy = _interior_point(polygon)
            panel["seed"] = [round(sx, 6), round(sy, 6)]

    def delete_key_point(self, name: str) -> str:
        self._kp(name)
        doc = self.doc
        doc["key_points"] = [kp for kp in doc["key_points"] if kp["name"] != name]
        before = len(doc.get("lines", []))
        doc["lines"] = [ln for ln in doc.get("lines", []) if name not in (ln["from"], ln["to"])]
        removed = [f"{before - len(doc['lines'])} line(s)"]
        panels = [p for p in doc.get("panels", []) if name not in (p.get("key_points") or [])]
        if len(panels) != len(doc.get("panels", [])):
            removed.append(f"{len(doc['panels']) - len(panels)} panel(s)")
        doc["panels"] = panels
        for act in [a for a in doc.get("actuators", []) if a["key_point"] == name]:
            self._drop_control(act["name"], "actuators")
            removed.append(f"actuator {act['name']}")
        for motor in list(doc.get("motors", [])):
            if name in motor["carries"]:
                motor["carries"] = [k for k in motor["carries"] if k != name]
                if not motor["carries"]:
                    self._drop_control(motor["name"], "motors")
                    removed.append(f"motor {motor['name']}")
        if "merge" in doc:
            doc["merge"] = [g for g in ([k for k in group if k != name] for group in doc["merge"]) if len(g) >= 2]
            if not doc["merge"]:
                del doc["merge"]
        return f"deleted key point {name} and its {', '.join(removed)}"

    def rename_key_point(self, name: str, new_name: str) -> str:
        kp = self._kp(name)
        new_name = _check_name(new_name, "key point name")
        if new_name == name:
            return "unchanged"
        if any(k["name"] == new_name for k in self.doc["key_points"]):
            raise EditError(f"a key point named '{new_name}' already exists")
        kp["name"] = new_name
        swap = (lambda k: new_name if k == name else k)
        for ln in self.doc.get("lines", []):
            ln["from"], ln["to"] = swap(ln["from"]), swap(ln["to"])
        for p in self.doc.get("panels", []):
            if p.get("key_points"):
                p["key_points"] = [swap(k) for k in p["key_points"]]
        for a in self.doc.get("actuators", []):
            a["key_point"] = swap(a["key_point"])
        for m in self.doc.get("motors", []):
            m["carries"] = [swap(k) for k in m["carries"]]
        if "merge" in self.doc:
            self.doc["merge"] = [[swap(k) for k in g] for g in self.doc["merge"]]
        return f"renamed key point {name} to {new_name}"

    def set_axes(self, name: str, axes: list[str]) -> str:
        kp = self._kp(name)
        axes = self._axes(axes)
        if axes and any(name in m["carries"] for m in self.doc.get("motors", [])):
            raise EditError(f"key point '{name}' is carried by a motor, so it moves only with the horn")
        kp["axes"] = axes
        notes = []
        for act in [a for a in self.doc.get("actuators", []) if a["key_point"] == name and a["axis"] not in axes]:
            self._drop_control(act["name"], "actuators")
            notes.append(f"removed actuator {act['name']} (it drove axis {act['axis']})")
        if "limits" in kp:
            kp["limits"] = {a: v for a, v in kp["limits"].items() if a in axes}
            if not kp["limits"]:
                del kp["limits"]
        return f"key point {name} moves along {', '.join(axes) or 'no axis (fixed)'}" + \
            ("; " + "; ".join(notes) if notes else "")

    def set_key_point(self, name: str, z: Any = None, mass: Any = "keep") -> str:
        """Start height z (m) and mass (kg, or None to lump it from panel areas)."""
        kp = self._kp(name)
        if z is not None:
            z = _coord(z, "z")
            if "position" in kp:
                kp["position"][2] = z
            elif z == 0.0:
                kp.pop("z", None)
            else:
                kp["z"] = z
        if mass != "keep":
            if mass in (None, ""):
                kp.pop("mass", None)
            else:
                kp["mass"] = _number(mass, "mass", positive=True)
        return f"updated key point {name}"

    # --- actuators -----------------------------------------------------------------------
    def _control_names(self) -> set[str]:
        return {c["name"] for sec in ("actuators", "motors") for c in self.doc.get(sec, [])}

    def _drop_control(self, name: str, section: str) -> None:
        self.doc[section] = [c for c in self.doc.get(section, []) if c["name"] != name]
        if not self.doc[section]:
            del self.doc[section]
        for frame in self.doc.get("profile", []):
            frame.get("targets", {}).pop(name, None)

    def add_actuator(self, key_point: str, axis: str, name: str | None = None) -> str:
        kp = self._kp(key_point)
        if axis not in AXES:
            raise EditError(f"axis must be x, y or z, got {axis!r}")
        if any(a["key_point"] == key_point and a["axis"] == axis for a in self.doc.get("actuators", [])):
            raise EditError(f"key point '{key_point}' is already actuated along {axis}")
        if any(key_point in m["carries"] for m in self.doc.get("motors", [])):
            raise EditError(f"key point '{key_point}' is carried by a motor and cannot also have an actuator")
        taken = self._control_names()
        if name is None:
            name = f"act_{key_point}" if axis == "z" else f"act_{key_point}_{axis}"
            name = name if name not in taken else _fresh(taken, lambda i: f"{name}_{i + 2}")
        name = _check_name(name, "actuator name")
        if name in taken:
            raise EditError(f"an actuator or motor named '{name}' already exists")
        note = ""
        if axis not in kp["axes"]:
            kp["axes"] = self._axes(kp["axes"] + [axis])
            note = f" (and let {key_point} move along {axis})"
        self._section("actuators").append({
            "name": name, "key_point": key_point, "axis": axis, "range": list(DEFAULT_ACTUATOR_RANGE),
            "kp": Actuator.kp, "kv": Actuator.kv, "force_limit": Actuator.force_limit})
        return f"actuator {name} drives {key_point} along {axis}{note}"

    def update_actuator(self, name: str, new_name: str | None = None, range: list | None = None,
                        kp: Any = None, kv: Any = None, force_limit: Any = None) -> str:
        act = self._named("actuators", name, "actuator")
        if range is not None:
            if not isinstance(range, (list, tuple)) or len(range) != 2:
                raise EditError("range: expected [lower, upper] in metres")
            lo, hi = _coord(range[0], "range lower"), _coord(range[1], "range upper")
            if lo >= hi:
                raise EditError(f"range: lower {lo:g} must be below upper {hi:g}")
            act["range"] = [lo, hi]
        if kp is not None:
            act["kp"] = _number(kp, "kp", positive=True)
        if kv is not None:
            act["kv"] = _number(kv, "kv", non_negative=True)
        if force_limit is not None:
            act["force_limit"] = _number(force_limit, "force_limit", non_negative=True)
        if new_name is not None and new_name != name:
            new_name = _check_name(new_name, "actuator name")
            if new_name in self._control_names():
                raise EditError(f"an actuator or motor named '{new_name}' already exists")
            act["name"] = new_name
            for frame in self.doc.get("profile", []):
                targets = frame.get("targets", {})
                if name in targets:
                    frame["targets"] = {new_name if k == name else k: v for k, v in targets.items()}
        return f"updated actuator {act['name']}"

    def delete_actuator(self, name: str) -> str:
        self._named("actuators", name, "actuator")
        self._drop_control(name, "actuators")
        return f"deleted actuator {name}"

    # --- lines ---------------------------------------------------------------------------
    @staticmethod
    def _style(style: str) -> dict:
        if style not in LINE_STYLES:
            raise EditError(f"a line is one of {', '.join(LINE_STYLES)}, got {style!r}")
        return {"kind": "boundary"} if style == "boundary" else {"kind": "crease", "assignment": style}

    def add_line(self, start: str, end: str, style: str = "boundary") -> str:
        self._kp(start)
        self._kp(end)
        if start == end:
            raise EditError("a line needs two different key points")
        for i, ln in enumerate(self.doc.get("lines", [])):
            if {ln["from"], ln["to"]} == {start, end}:
                raise EditError(f"lines[{i}] ({ln['from']}-{ln['to']}) already joins {start} and {end}")
        self._section("lines").append({"from": start, "to": end, **self._style(style)})
        return f"added {style} line {start}-{end}"

    def set_line(self, index: int, style: str) -> str:
        ln = self._line(index)
        ln.pop("assignment", None)
        if style == "boundary":  # crease mechanics (stiffness, angles) go with the crease
            for key in [k for k in ln if k not in ("from", "to", "kind")]:
                del ln[key]
        ln.update(self._style(style))
        return f"lines[{index}] ({ln['from']}-{ln['to']}) is now {style}"

    def delete_line(self, index: int) -> str:
        ln = self._line(index)
        del self.doc["lines"][index]
        return f"deleted line {ln['from']}-{ln['to']}"

    # --- panels --------------------------------------------------------------------------
    def probe_region(self, x: Any, y: Any) -> dict:
        """The region a click at (x, y) would make a panel of, by the core's detection.

        Returns {"ok": True, "key_points", "points"} or {"ok": False, "problem": CLI text} (never edits).
        """
        x, y = _coord(x, "x"), _coord(y, "y")
        try:
            pattern = pattern_from_dict(copy.deepcopy(self.doc), check=False)
        except PatternError as error:
            return {"ok": False, "problem": f"fix these first: {error}"}
        if not _lines_ok(pattern):
            return {"ok": False, "problem": "draw lines that close a region first: the pattern has no lines"}
        crossing = [p for p in check_lines(pattern) if "crosses" in p.what or "overlaps" in p.what
                    or "T-junction" in p.what]
        if crossing:
            return {"ok": False, "problem": f"fix the crossing lines first: {crossing[0]}"}
        spec = PanelSpec("new_panel", seed=(x, y))
        as_creases = dataclasses.replace(
            pattern, panels=(spec,),
            lines=tuple(dataclasses.replace(ln, kind="crease") for ln in pattern.lines))
        try:
            (panel,) = detect_panels(as_creases)
        except PatternError as error:
            # the panel does not exist yet, so the message is the CLI's without its "panel '...':" head
            problem = error.problems[0]
            return {"ok": False, "problem": problem.what, "where": problem.where, "what": problem.what}
        names = [pattern.key_points[k].name for k in panel.cycle]
        return {"ok": True, "key_points": names, "points": [list(pattern.key_points[k].flat) for k in panel.cycle]}

    def add_panel(self, x: Any, y: Any, name: str | None = None) -> str:
        """A panel on the closed region around the click; refused where the click closes no region."""
        x, y = _coord(x, "x"), _coord(y, "y")
        probe = self.probe_region(x, y)
        if not probe["ok"]:
            raise EditError(probe["problem"])
        regions = check_document(self.doc).regions
        for other, region in regions.items():
            if region and set(region["key_points"]) == set(probe["key_points"]):
                raise EditError(f"panel '{other}' already covers the region {', '.join(probe['key_points'])}")
        taken = {p["name"] for p in self.doc.get("panels", [])}
        name = _fresh(taken, lambda i: f"panel{i + 1}") if name is None else _check_name(name, "panel name")
        if name in taken:
            raise EditError(f"a panel named '{name}' already exists")
        self._section("panels").append({"name": name, "seed": [x, y]})
        return f"panel {name} on region {', '.join(probe['key_points'])}"

    def rename_panel(self, name: str, new_name: str) -> str:
        panel = self._named("panels", name, "panel")
        new_name = _check_name(new_name, "panel name")
        if new_name != name and any(p["name"] == new_name for p in self.doc["panels"]):
            raise EditError(f"a panel named '{new_name}' already exists")
        panel["name"] = new_name
        return f"renamed panel {name} to {new_name}"

    def delete_panel(self, name: str) -> str:
        self._named("panels", name, "panel")
        self.doc["panels"] = [p for p in self.doc["panels"] if p["name"] != name]
        return f"deleted panel {name}"

    # --- objects -------------------------------------------------------------------------
    def add_object(self, shape: str, x: Any, y: Any, name: str | None = None) -> str:
        if shape not in ("sphere", "box"):
            raise EditError(f"an object is a sphere or a box, got {shape!r}")
        x, y = _coord(x, "x"), _coord(y, "y")
        defaults = copy.deepcopy(DEFAULT_SPHERE if shape == "sphere" else DEFAULT_BOX)
        taken = {o["name"] for o in self.doc.get("objects", [])}
        name = _fresh(taken, lambda i: f"{shape}{i + 1}") if name is None else _check_name(name, "object name")
        if name in taken:
            raise EditError(f"an object named '{name}' already exists")
        # resting on the flat sheet, 1 mm above it
        z = round(defaults["size"][-1] + 0.001, COORD_DECIMALS)
        self._section("objects").append({
            "name": name, "shape": shape, "size": defaults["size"], "mass": defaults["mass"],
            "position": [x, y, z], "quaternion": [1.0, 0.0, 0.0, 0.0], "friction": defaults["friction"],
            "free": True})
        return f"added {shape} {name} at ({x:g}, {y:g}, {z:g})"

    def update_object(self, name: str, new_name: str | None = None, size: list | None = None, mass: Any = None,
                      position: list | None = None, friction: Any = None, free: bool | None = None) -> str:
        obj = self._named("objects", name, "object")
        if size is not None:
            want = 1 if obj["shape"] == "sphere" else 3
            if not isinstance(size, (list, tuple)) or len(size) != want:
                raise EditError(f"size: a {obj['shape']} takes {want} number(s) in metres")
            obj["size"] = [_coord(v, "size") for v in size]
            if any(v <= 0 for v in obj["size"]):
                raise EditError("size: must be positive")
        if mass is not None:
            obj["mass"] = _number(mass, "mass", positive=True)
        if position is not None:
            if not isinstance(position, (list, tuple)) or len(position) != 3:
                raise EditError("position: expected x, y, z in metres")
            obj["position"] = [_coord(v, "position") for v in position]
        if friction is not None:
            obj["friction"] = _number(friction, "friction", non_negative=True)
        if free is not None:
            obj["free"] = bool(free)
        if new_name is not None and new_name != name:
            new_name = _check_name(new_name, "object name")
            if any(o["name"] == new_name for o in self.doc["objects"]):
                raise EditError(f"an object named '{new_name}' already exists")
            obj["name"] = new_name
            task = self.doc.get("task")
            if isinstance(task, dict) and task.get("object") == name:
                task["object"] = new_name
        return f"updated object {obj['name']}"

    def move_object(self, name: str, x: Any, y: Any) -> str:
        obj = self._named("objects", name, "object")
        obj["position"] = [_coord(x, "x"), _coord(y, "y"), obj["position"][2]]
        return f"moved object {name}"

    def delete_object(self, name: str) -> str:
        self._named("objects", name, "object")
        self.doc["objects"] = [o for o in self.doc["objects"] if o["name"] != name]
        if not self.doc["objects"]:
            del self.doc["objects"]
        task = self.doc.get("task")
        note = ""
        if isinstance(task, dict) and task.get("object") == name:
            del self.doc["task"]
            note = " (and the task that watched it)"
        return f"deleted object {name}{note}"

    # --- the mechanism: every other section, edited whole ---------------------------------
    def set_section(self, section: str, value: Any) -> str:
        """Replace one section of the document (motors, profile, material, task, ...) with ``value``.

        ``value`` is the section as the pattern file writes it (``pattern_to_dict``: degrees where the
        file has ``_deg`` keys); null or empty removes the section. Only its shape is checked here (a
        list of mappings, a mapping): whether the pattern builds is shown as the problems
        ``origami build`` reports, so a half-finished motor stays in the page to be finished.
        """
        if section not in SECTION_SHAPES:
            raise EditError(f"the editor sets the sections {', '.join(SECTION_SHAPES)}, not {section!r}")
        shape = SECTION_SHAPES[section]
        if value in (None, [], {}):
            self.doc.pop(section, None)
            return f"removed {section}"
        if shape == "list" and not (isinstance(value, list) and all(isinstance(v, dict) for v in value)):
            raise EditError(f"{section}: expected a list of entries, got {_shown(value)}")
        if shape == "groups" and not (isinstance(value, list) and all(
                isinstance(g, list) and all(isinstance(k, str) for k in g) for g in value)):
            raise EditError(f"{section}: expected groups of key point names, got {_shown(value)}")
        if shape == "mapping" and not isinstance(value, dict):
            raise EditError(f"{section}: expected a mapping, got {_shown(value)}")
        if section in NAMED_SECTIONS:
            names = [v.get("name") for v in value]
            if any(not isinstance(n, str) or not n for n in names):
                raise EditError(f"{section}: every entry needs a name")
            if len(set(names)) != len(names):
                raise EditError(f"{section}: two entries share a name")
        if section in ("motors", "actuators"):
            other = "actuators" if section == "motors" else "motors"
            clash = {v["name"] for v in value} & {c["name"] for c in self.doc.get(other, [])}
            if clash:
                raise EditError(f"an actuator and a motor may not share the name '{sorted(clash)[0]}'")
        self.doc[section] = copy.deepcopy(value)
        return f"updated {section}"

    def set_key_point_position(self, name: str, position: list | None = None) -> str:
        """The key point's start position (x, y, z) in metres, for designs that start folded; None: flat."""
        kp = self._kp(name)
        if position is None:
            kp.pop("position", None)
            return f"key point {name} starts flat"
        if not isinstance(position, (list, tuple)) or len(position) != 3:
            raise EditError("position: expected x, y, z in metres")
        kp["position"] = [_coord(v, f"position {axis}") for v, axis in zip(position, AXES)]
        kp.pop("z", None)
        return f"key point {name} starts at ({', '.join(f'{v:g}' for v in kp['position'])})"

    def set_carrier(self, name: str, motor: str | None = None) -> str:
        """Fix the key point to ``motor``'s horn (None: to no motor). A carried key point moves only
        with the horn, so it loses its own axes, and the actuators that drove them."""
        kp = self._kp(name)
        if motor is not None:
            self._named("motors", motor, "motor")
        for m in self.doc.get("motors", []):
            if name in m["carries"] and m["name"] != motor:
                m["carries"] = [k for k in m["carries"] if k != name]
        if motor is None:
            return f"key point {name} is carried by no motor"
        carrier = self._named("motors", motor, "motor")
        if name not in carrier["carries"]:
            carrier["carries"] = list(carrier["carries"]) + [name]
        kp["axes"] = []
        kp.pop("limits", None)
        dropped = [a["name"] for a in self.doc.get("actuators", []) if a["key_point"] == name]
        for act in dropped:
            self._drop_control(act, "actuators")
        note = f" (removed actuator {', '.join(dropped)})" if dropped else ""
        return f"key point {name} is carried by {motor}{note}"

    def set_key_point_limits(self, name: str, axis: str, limits: list | None = None) -> str:
        """A mechanical stop on one of the key point's axes: [lower, upper] travel from its start, m; None: none."""
        kp = self._kp(name)
        if axis not in kp["axes"]:
            raise EditError(f"key point '{name}' does not move along {axis!r}, so it takes no limit there")
        current = dict(kp.get("limits") or {})
        if limits is None:
            current.pop(axis, None)
        else:
            if not isinstance(limits, (list, tuple)) or len(limits) != 2:
                raise EditError("limits: expected lower, upper in metres")
            current[axis] = [_coord(limits[0], "lower limit"), _coord(limits[1], "upper limit")]
        if current:
            kp["limits"] = current
        else:
            kp.pop("limits", None)
        return f"key point {name}: " + (f"{axis} travels {current[axis][0]:g} to {current[axis][1]:g} m"
                                         if axis in current else f"no limit along {axis}")

    def set_line_mechanics(self, index: int, stiffness: Any = "keep", damping: Any = "keep",
                           rest_angle_deg: Any = "keep", target_angle_deg: Any = "keep") -> str:
        """A crease's own stiffness (N/rad), damping (N s/rad), rest and target angles (deg).

        "keep" leaves a value as it is; "" or None removes it, so the pattern's crease defaults apply."""
        ln = self._line(index)
        if ln["kind"] != "crease":
            raise EditError(f"lines[{index}] ({ln['from']}-{ln['to']}) is a boundary: only creases fold")
        for key, value in (("stiffness", stiffness), ("damping", damping), ("rest_angle_deg", rest_angle_deg),
                           ("target_angle_deg", target_angle_deg)):
            if value == "keep":
                continue
            if value in (None, ""):
                ln.pop(key, None)
            elif key.endswith("_deg"):
                angle = _number(value, key)
                if not -180.0 <= angle <= 180.0:
                    raise EditError(f"{key}: fold angles lie in [-180, 180] deg, got {angle:g}")
                ln[key] = angle
            else:
                ln[key] = _number(value, key, non_negative=True)
        return f"updated crease lines[{index}] ({ln['from']}-{ln['to']})"

    def profile_preset(self, preset: str) -> str:
        """Replace the profile with a named preset (``PROFILE_PRESETS``), for every motor of the pattern."""
        from ..motors.throw import CATAPULT_THROW
        from ..sim.profile import ramp_keyframes

        if preset not in PROFILE_PRESETS:
            raise EditError(f"profile preset: one of {', '.join(PROFILE_PRESETS)}, got {preset!r}")
        motors = [m.get("name") for m in self.doc.get("motors", [])]
        if not motors:
            raise EditError("the catapult throw turns motors: add the motors first")
        frames = ramp_keyframes({name: CATAPULT_THROW.angle_rad for name in motors}, CATAPULT_THROW.speed_rad_s)
        try:  # written as the file writes it (degrees that read back as exactly these radians)
            pattern = pattern_from_dict(copy.deepcopy(self.doc), check=False)
            self.doc["profile"] = pattern_to_dict(dataclasses.replace(pattern, profile=frames))["profile"]
        except PatternError:  # the rest does not parse yet: plain degrees
            self.doc["profile"] = [{"t": float(k.time), "targets": {n: math.degrees(v) for n, v in k.targets.items()}}
                                   for k in frames]
        return (f"profile: every motor turns {math.degrees(CATAPULT_THROW.angle_rad):g} deg at "
                f"{CATAPULT_THROW.speed_rad_s:g} rad/s")

    def load_design(self, family: str, values: dict | None = None) -> str:
        """Regenerate the pattern from a registry design (``designs.registry``) at ``values``; undoable."""
        from ..designs.registry import DESIGNS

        if family not in DESIGNS:
            raise EditError(f"no design family '{family}' (known: {', '.join(DESIGNS)})")
        entry = DESIGNS[family]
        try:
            design = entry.design(values or {})
        except ValueError as error:
            raise EditError(str(error)) from None
        self.doc = pattern_to_dict(entry.build(**design))
        self.path = None
        return f"{family} at " + ", ".join(f"{k} = {v:g}" for k, v in design.items())

    # --- the whole pattern ---------------------------------------------------------------
    def set_name(self, name: str) -> str:
        self.doc["name"] = _check_name(name, "pattern name")
        return f"pattern name is {self.doc['name']}"

    def new(self, name: str = "untitled") -> str:
        self.doc = empty_document(_check_name(name, "pattern name"))
        self.path = None
        return "new pattern"

    # --- what the page draws -------------------------------------------------------------
    def check(self) -> CheckResult:
        with self.lock:
            return check_document(copy.deepcopy(self.doc))

    def view(self) -> dict:
        """Everything the page draws: the document, problems, regions, history and file state."""
        with self.lock:
            doc = copy.deepcopy(self.doc)
            result = check_document(copy.deepcopy(doc))
            return {"doc": doc, "problems": result.problems, "regions": result.regions, "valid": result.valid,
                    "can_undo": bool(self.undo_stack), "can_redo": bool(self.redo_stack), "path": self.path}

    # --- runs ------------------------------------------------------------------------------
    def runnable_pattern(self) -> tuple[CreasePattern, str]:
        """The pattern as built for a run, and a note: one with actuators but no profile gets
        ``default_profile`` (each actuator ramped to its top) so a run shows the fold; the document
        is not changed. PatternError when it does not build."""
        pattern = self.pattern(check=True)
        if not pattern.profile and (pattern.actuators or pattern.motors):
            return (dataclasses.replace(pattern, profile=default_profile(pattern)),
                    "no profile in the pattern: the run ramps every actuator from its start to its top")
        return pattern, ""


def default_profile(pattern: CreasePattern) -> tuple[Keyframe, ...]:
    """Hold for 0.3 s, then ramp every actuator and motor from its start (0, clamped) to its upper limit in 1 s."""
    start = {}
    top = {}
    for name, (lo, hi) in [(a.name, a.ctrl_range) for a in pattern.actuators] + \
                          [(m.name, m.ctrl_range) for m in pattern.motors]:
        start[name] = min(max(0.0, lo), hi)
        top[name] = hi
    return (Keyframe(0.0, dict(start)), Keyframe(0.3, dict(start)), Keyframe(1.3, top))


_COMMANDS: dict[str, Callable[..., str]] = {
    name: getattr(EditorSession, name) for name in (
        "add_key_point", "move_key_point", "delete_key_point", "rename_key_point", "set_axes", "set_key_point",
        "add_actuator", "update_actuator", "delete_actuator", "add_line", "set_line", "delete_line",
        "add_panel", "rename_panel", "delete_panel", "add_object", "update_object", "move_object",
        "delete_object", "set_name", "new", "undo", "redo", "set_section", "set_key_point_position",
        "set_line_mechanics", "profile_preset", "load_design", "set_key_point_limits", "set_carrier",
    )
}
