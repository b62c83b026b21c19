"""The start page's list: the built-in examples and the files of any library folders, with thumbnails.

A thumbnail is the crease pattern's lines scaled into a unit square, as [x0, y0, x1, y1, style]
rows (style: boundary, mountain, valley or unassigned), so the page draws it as SVG.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path

from ..pattern.errors import PatternError

LIBRARY_SUFFIXES = (".yaml", ".fold", ".svg")


@dataclass(frozen=True)
class Entry:
    """One file the start page offers: id (what the page sends back), its label, where it comes from."""

    id: str
    name: str
    source: str
    path: Path


def list_entries(library_dirs: tuple[Path, ...] = ()) -> list[Entry]:
    """Built-in examples first, then each library folder's pattern files (searched one level deep)."""
    from ..resources import patterns_dir

    entries = [Entry(f"example:{p.stem}", p.stem, "example", p) for p in sorted(patterns_dir().glob("*.yaml"))]
    for k, folder in enumerate(library_dirs):
        files = sorted(p for p in Path(folder).glob("**/*") if p.suffix.lower() in LIBRARY_SUFFIXES
                       and len(p.relative_to(folder).parts) <= 2 and p.is_file())
        for p in files:
            label = str(p.relative_to(folder))
            entries.append(Entry(f"library{k}:{label}", label, Path(folder).name, p))
    return entries


def thumbnail(path: Path) -> tuple[list[list], str]:
    """The pattern's lines in a unit square (y up), and "" or, when the file does not load, why not."""
    from ..pattern.formats import load_any

    try:
        pattern = load_any(path)
    except PatternError as error:
        # the first problem without the file's path (the card names the file already)
        return [], error.problems[0].what if error.problems else str(error)
    except (OSError, ValueError, NotImplementedError) as error:
        return [], f"cannot be read: {type(error).__name__}"
    flat = {kp.name: kp.flat for kp in pattern.key_points}
    if not flat:
        return [], "no key points"
    xs = [p[0] for p in flat.values()]
    ys = [p[1] for p in flat.values()]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    rows = []
    for ln in pattern.lines:
        (x0, y0), (x1, y1) = flat[ln.start], flat[ln.end]
        style = "boundary" if ln.kind == "boundary" else ln.assignment
        rows.append([round((x0 - min(xs)) / span, 4), round((y0 - min(ys)) / span, 4),
                     round((x1 - min(xs)) / span, 4), round((y1 - min(ys)) / span, 4), style])
    return rows, ""


class Library:
    """The entries, listed once, and their thumbnails, each computed once when first asked for (a large
    FOLD file takes seconds to read, so the page lists first and fills thumbnails in as they come)."""

    def __init__(self, library_dirs: tuple[Path, ...] = ()):
        self.library_dirs = tuple(Path(d) for d in library_dirs)
        self._lock = threading.Lock()
        self._entries: dict[str, Entry] | None = None
        self._thumbnails: dict[str, tuple[list, str]] = {}

    def _all(self) -> dict[str, Entry]:
        with self._lock:
            if self._entries is None:
                self._entries = {e.id: e for e in list_entries(self.library_dirs)}
            return self._entries

    def listing(self) -> list[dict]:
        return [{"id": e.id, "name": e.name, "source": e.source} for e in self._all().values()]

    def entry(self, entry_id: str) -> Entry | None:
        return self._all().get(entry_id)

    def thumbnail(self, entry_id: str) -> tuple[list, str] | None:
        """The entry's thumbnail rows and why it has none ("" when it has); None for an id not listed."""
        entry = self.entry(entry_id)
        if entry is None:
            return None
        if entry_id not in self._thumbnails:
            self._thumbnails[entry_id] = thumbnail(entry.path)
        return self._thumbnails[entry_id]
