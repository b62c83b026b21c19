"""The editor's HTTP shell: serves the page and maps JSON requests onto an EditorSession.

Loopback only (127.0.0.1). All logic lives in ``session``; this module parses requests, decides
who may make them, calls the session and writes JSON back.

Who may drive the editor (any web page the user visits can send requests to 127.0.0.1):

* every request must name the editor itself in ``Host`` (127.0.0.1:PORT or localhost:PORT), so a
  DNS-rebinding page, whose requests carry its own host name, gets 403 and reads nothing;
* a POST must be ``Content-Type: application/json``: a cross-origin page can only send that after a
  CORS preflight, which this server never grants (no Access-Control-Allow-* headers), so 415 refuses
  the "simple" text/plain and form posts a page may send without one;
* a POST whose ``Origin`` is present must be the editor's own (http://127.0.0.1:PORT or
  http://localhost:PORT; "null" is foreign), and one whose ``Sec-Fetch-Site`` is present must be
  same-origin: 403 otherwise. Neither header is required: browsers always send Origin on a POST
  (Fetch standard), so only non-browser clients (curl, scripts, tests) omit it, and those run as the
  user already.

Bodies: Content-Length must be a plain number (400) within MAX_BODY (413); the body must arrive
within ``read_timeout_s`` (408), be UTF-8 (400) and one JSON object (400) with numbers of at most
MAX_INT_DIGITS digits (400); fields of the wrong type are 400. Every refusal is a one-line JSON error,
delivered before the connection closes; an unexpected failure is a JSON 500, never a dropped line.
"""

from __future__ import annotations

import json
import socket
import sys
import threading
import time
import traceback
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from typing import Any, Callable
from urllib.parse import parse_qs

import numpy as np

from ..pattern.errors import PatternError
from .jobs import FOLD_SECONDS, MAX_RUN_SECONDS, RunJob, SweepJob, evaluate_design, fold_work, simulate_work
from .library import Library
from .session import EditError, EditorSession, PathRefused, describe_problem

HOST = "127.0.0.1"
_JS = "text/javascript; charset=utf-8"
_STATIC = {"index.html": "text/html; charset=utf-8", "editor.js": _JS, "editor.css": "text/css; charset=utf-8",
           "view3d.js": _JS, "mechanism.js": _JS, "explore.js": _JS}
# three.js as npm installs it (web/package.json, ``make gui-js``), served with its licence
_THREE = {"three.module.js": ("build/three.module.js", _JS), "three.core.js": ("build/three.core.js", _JS),
          "OrbitControls.js": ("examples/jsm/controls/OrbitControls.js", _JS),
          "LICENSE": ("LICENSE", "text/plain; charset=utf-8")}
# The coarse sweep's grid per parameter: at most this many values (a 6 x 6 grid takes a minute or so)
MAX_SWEEP_SIDE = 12
MAX_BODY = 20 * 1024 * 1024
# No coordinate, mass or index needs more digits; more would overflow float() deep in an edit
# (and past 4300 digits Python's int() itself refuses), so the body is refused up front.
MAX_INT_DIGITS = 100
READ_TIMEOUT_S = 10.0
# After a refusal, unread request bytes are drained (at most this much, this long) before closing:
# closing a socket with unread input sends a reset, which can destroy the reply before it is read.
DRAIN_BYTES = 1024 * 1024
DRAIN_S = 1.0
# Sent with every reply: no framing (a framed editor could be clicked through by a foreign page),
# no content sniffing (a JSON reply is never run as a script).
SECURITY_HEADERS = {"X-Frame-Options": "DENY", "Content-Security-Policy": "frame-ancestors 'none'",
                    "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer"}


def _static(name: str) -> bytes:
    return resources.files("origami_ros.gui").joinpath("static", name).read_bytes()


def _three(name: str) -> bytes:
    """A three.js file from web/node_modules; RequestRefused (404) saying how to install it when missing."""
    path = resources.files("origami_ros.gui").joinpath("web", "node_modules", "three", _THREE[name][0])
    try:
        return path.read_bytes()
    except OSError:
        raise RequestRefused(HTTPStatus.NOT_FOUND, "three.js is not installed: run 'make gui-js' "
                                                   "(npm ci in origami_ros/gui/web)") from None


class EditorServer(ThreadingHTTPServer):
    """A ThreadingHTTPServer that holds one EditorSession.

    root: the folder open, save and export are confined to (default: the session's, which is the
    working directory it was made in). read_timeout_s: how long a request may take to arrive.
    """

    daemon_threads = True

    def __init__(self, session: EditorSession, port: int = 8765, quiet: bool = True,
                 root: str | Path | None = None, read_timeout_s: float = READ_TIMEOUT_S,
                 library: tuple[str | Path, ...] = ()):
        if root is not None:
            session.root = root
        self.session = session
        self.library = Library(tuple(Path(d) for d in library))
        self.run_job: RunJob | None = None
        self.sweep_job: SweepJob | None = None
        self.jobs_lock = threading.Lock()
        self.quiet = quiet
        self.read_timeout_s = read_timeout_s
        super().__init__((HOST, port), _Handler)
        port = self.server_address[1]
        names = (HOST, "localhost")
        # a browser leaves the default port out of Host and Origin
        self.allowed_hosts = frozenset({f"{name}:{port}" for name in names} | (set(names) if port == 80 else set()))
        self.allowed_origins = frozenset(f"http://{host}" for host in self.allowed_hosts)

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.server_address[1]}/"


class RequestRefused(Exception):
    """A request refused before it reaches the session: an HTTP status and a one-line reason."""

    def __init__(self, status: HTTPStatus, message: str):
        super().__init__(message)
        self.status = status


def _problem_payload(error: PatternError) -> list[dict]:
    return [describe_problem(p) for p in error.problems]


def _bounded_int(digits: str) -> int:
    """json's parse_int: an integer of at most MAX_INT_DIGITS digits."""
    if len(digits.lstrip("-")) > MAX_INT_DIGITS:
        raise RequestRefused(HTTPStatus.BAD_REQUEST,
                             f"bad request body: a number has over {MAX_INT_DIGITS} digits")
    return int(digits)


def _field(body: dict, key: str, types: tuple[type, ...], default: Any, what: str) -> Any:
    """body[key] if it is one of ``types`` (missing or null: default); 400 otherwise."""
    value = body.get(key)
    if value is None:
        return default
    # bool is an int to Python, but no field here takes true for a number
    if isinstance(value, bool) or not isinstance(value, types):
        raise RequestRefused(HTTPStatus.BAD_REQUEST,
                             f"bad request body: '{key}' must be {what}, got {type(value).__name__}")
    return value


def _short(text: str, limit: int = 60) -> str:
    """A header value fit to quote in a one-line error."""
    return text if len(text) <= limit else text[:limit] + "..."


class _Handler(BaseHTTPRequestHandler):
    server: EditorServer

    def setup(self) -> None:
        # a client that sends less than it announced (or nothing) must not hold a thread forever
        self.timeout = self.server.read_timeout_s
        super().setup()

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (the base class's name)
        if not self.server.quiet:
            super().log_message(format, *args)

    # --- plumbing ------------------------------------------------------------------------
    def _send(self, body: bytes, content_type: str, status: int = 200, headers: dict | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        for k, v in {**SECURITY_HEADERS, **(headers or {})}.items():
            self.send_header(k, v)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, payload: Any, status: int = 200) -> None:
        self._send(json.dumps(payload).encode(), "application/json", status)

    def _refuse(self, status: HTTPStatus, message: str) -> None:
        """Answer a one-line JSON error, then drain what the client still sends, so it reads the answer."""
        self._json({"ok": False, "error": message}, status)
        self.close_connection = True
        try:
            self.wfile.flush()
            self.connection.shutdown(socket.SHUT_WR)
            self.connection.settimeout(DRAIN_S)
            deadline, drained = time.monotonic() + DRAIN_S, 0
            while drained < DRAIN_BYTES and time.monotonic() < deadline:
                chunk = self.rfile.read1(65536)
                if not chunk:
                    break
                drained += len(chunk)
        except OSError:  # the client went away or went quiet: nothing left to deliver
            pass

    def _check_host(self) -> None:
        """403 unless the request names this editor, which defeats DNS rebinding."""
        host = (self.headers.get("Host") or "").strip().lower()
        if host not in self.server.allowed_hosts:
            raise RequestRefused(HTTPStatus.FORBIDDEN,
                                 f"Host '{_short(host)}' is not this editor ({sorted(self.server.allowed_hosts)[0]})")

    def _check_post(self) -> None:
        """403 for a foreign page's POST, 415 for anything but JSON (see the module's docstring)."""
        origin = self.headers.get("Origin")
        if origin is not None and origin.strip().lower() not in self.server.allowed_origins:
            raise RequestRefused(HTTPStatus.FORBIDDEN, f"Origin '{_short(origin)}' is not this editor's page")
        fetch_site = self.headers.get("Sec-Fetch-Site")
        if fetch_site is not None and fetch_site.strip().lower() not in ("same-origin", "none"):
            raise RequestRefused(HTTPStatus.FORBIDDEN,
                                 f"Sec-Fetch-Site '{_short(fetch_site)}': only the editor's own page may post")
        content_type = (self.headers.get("Content-Type") or "").split(";", 1)[0].strip().lower()
        if content_type != "application/json":
            raise RequestRefused(HTTPStatus.UNSUPPORTED_MEDIA_TYPE,
                                 f"POST bodies must be Content-Type: application/json, not '{_short(content_type)}'")

    def _body(self) -> dict:
        """The request's JSON object; RequestRefused (400, 408, 411, 413) for anything else."""
        lengths = self.headers.get_all("Content-Length") or []
        if len(lengths) > 1:
            raise RequestRefused(HTTPStatus.BAD_REQUEST, "bad request: more than one Content-Length")
        if not lengths:
            if self.headers.get("Transfer-Encoding"):
                raise RequestRefused(HTTPStatus.LENGTH_REQUIRED, "bad request: send a Content-Length, not chunks")
            return {}
        declared = lengths[0].strip()
        if not (declared.isascii() and declared.isdigit()):
            raise RequestRefused(HTTPStatus.BAD_REQUEST,
                                 f"bad request: Content-Length '{_short(declared, 20)}' is not a number of bytes")
        if len(declared) > len(str(MAX_BODY)) or int(declared) > MAX_BODY:
            raise RequestRefused(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                                 f"request too large: Content-Length over the limit of {MAX_BODY} bytes")
        length = int(declared)
        try:
            raw = self.rfile.read(length) if length else b""
        except TimeoutError:
            raise RequestRefused(HTTPStatus.REQUEST_TIMEOUT,
                                 f"the body did not arrive within {self.server.read_timeout_s:g} s "
                                 f"(Content-Length {length})") from None
        if len(raw) < length:
            raise RequestRefused(HTTPStatus.BAD_REQUEST,
                                 f"bad request: the body ended after {len(raw)} of its Content-Length {length} bytes")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as error:
            raise RequestRefused(HTTPStatus.BAD_REQUEST,
                                 f"bad request body: not UTF-8 text (byte {error.start})") from None
        try:
            data = json.loads(text or "{}", parse_int=_bounded_int)
        except json.JSONDecodeError as error:
            raise RequestRefused(HTTPStatus.BAD_REQUEST, f"bad request body: not JSON ({error.msg} at line "
                                                         f"{error.lineno} column {error.colno})") from None
        except (ValueError, RecursionError):  # nested too deeply for the parser
            raise RequestRefused(HTTPStatus.BAD_REQUEST, "bad request body: JSON nested too deeply") from None
        if not isinstance(data, dict):
            raise RequestRefused(HTTPStatus.BAD_REQUEST,
                                 f"bad request body: expected a JSON object, got {type(data).__name__}")
        return data

    # --- routes --------------------------------------------------------------------------
    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        path, _, query_text = self.path.partition("?")
        query = {k: v[-1] for k, v in parse_qs(query_text).items()}
        session = self.server.session
        server = self.server

        def route() -> None:
            self._check_host()
            if path in ("/", "/index.html"):
                self._send(_static("index.html"), _STATIC["index.html"])
            elif path.startswith("/static/") and path[len("/static/"):] in _STATIC:
                name = path[len("/static/"):]
                self._send(_static(name), _STATIC[name])
            elif path.startswith("/static/three/") and path[len("/static/three/"):] in _THREE:
                name = path[len("/static/three/"):]
                self._send(_three(name), _THREE[name][1])
            elif path == "/api/library":
                self._json({"ok": True, "entries": server.library.listing()})
            elif path == "/api/thumbnail":
                found = server.library.thumbnail(query.get("id", ""))
                if found is None:
                    raise RequestRefused(HTTPStatus.NOT_FOUND, f"no library entry {_short(query.get('id', ''))!r}")
                self._json({"ok": True, "id": query["id"], "lines": found[0], "problem": found[1]})
            elif path == "/api/run":
                job = server.run_job
                if job is None or str(job.id) != query.get("run", str(job.id)):
                    self._json({"ok": False, "error": "that run is over: start another"})
                else:
                    self._json(job.since(_query_int(query, "since")))
            elif path == "/api/sweep":
                job = server.sweep_job
                self._json(job.state() if job is not None else {"ok": False, "error": "no sweep has run"})
            elif path == "/api/choices":
                self._json(_choices())
            elif path == "/favicon.ico":
                self._send(b"", "image/x-icon", HTTPStatus.NO_CONTENT)
            elif path == "/api/state":
                self._json(session.view())
            elif path == "/api/examples":
                from ..resources import builtin_patterns

                self._json({"examples": builtin_patterns()})
            elif path == "/api/yaml":
                self._send(session.yaml_text().encode(), "application/x-yaml")
            else:
                raise RequestRefused(HTTPStatus.NOT_FOUND, f"no such page {_short(path)}")
        self._guard(path, route)

    def do_POST(self) -> None:  # noqa: N802
        path = self.path.split("?", 1)[0]
        session = self.server.session

        def text(body: dict, key: str, default: str = "") -> str:
            return _field(body, key, (str,), default, "a string")

        routes: dict[str, Callable[[dict], str]] = {
            "/api/command": lambda b: session.apply(_field(b, "op", (str,), "", "a command name"),
                                                    _field(b, "args", (dict,), {}, "an object")),
            "/api/open": lambda b: session.open(text(b, "path")),
            "/api/open_text": lambda b: session.open_text(text(b, "filename", "upload.yaml"), text(b, "text")),
            "/api/save": lambda b: session.save(text(b, "path") or None),
            "/api/export_mjcf": lambda b: session.export_mjcf(text(b, "path")),
        }

        def route() -> None:
            self._check_host()
            self._check_post()
            if path in routes:
                notice = routes[path](self._body())
                self._json({"ok": True, "notice": notice, "view": session.view()})
            elif path == "/api/probe":
                self._json(session.probe_region(**_xy(self._body())))
            elif path == "/api/mjcf":
                self._body()
                self._json({"ok": True, "xml": session.mjcf()})
            elif path == "/api/open_library":
                entry = self.server.library.entry(text(self._body(), "id"))
                if entry is None:
                    raise EditError("no such entry in the start page's list")
                notice = session.open_listed(entry.path, entry.name)
                self._json({"ok": True, "notice": notice, "view": session.view()})
            elif path == "/api/run":
                body = self._body()
                seconds = _field(body, "seconds", (int, float), None, "a number of seconds")
                preset = _field(body, "preset", (str,), None, "a preset name") or None
                pattern, note = session.runnable_pattern()
                seconds = min(float(seconds or pattern.task.seconds), MAX_RUN_SECONDS)
                job = self._start_run("simulate", simulate_work(pattern, seconds, preset))
                self._json({"ok": True, "run": job.id, "seconds": seconds, "note": note})
            elif path == "/api/fold":
                percent = _field(self._body(), "percent", (int, float), None, "a percentage")
                if percent is None or not 0.0 <= float(percent) <= 100.0:
                    raise EditError("the fold percentage lies in [0, 100]")
                pattern = session.pattern(check=True)
                if not any(ln.kind == "crease" and ln.target_angle is not None for ln in pattern.lines):
                    raise EditError("no crease has a target angle, so there is nothing to fold to "
                                    "(give creases a target angle in the line's inspector)")
                job = self._start_run("fold", fold_work(pattern, float(percent) / 100.0, FOLD_SECONDS))
                self._json({"ok": True, "run": job.id, "percent": float(percent)})
            elif path == "/api/stop":
                self._body()
                for job in (self.server.run_job, self.server.sweep_job):
                    if job is not None:
                        job.cancel()
                self._json({"ok": True, "notice": "stopped"})
            elif path == "/api/evaluate":
                body = self._body()
                family = text(body, "family", "catapult")
                values = _field(body, "values", (dict,), {}, "an object of parameter values")
                preset = text(body, "preset", "fast")
                try:
                    result = evaluate_design(family, values, preset)
                except (ValueError, KeyError) as error:
                    raise EditError(str(error.args[0] if error.args else error)) from None
                self._json({"ok": True, "evaluation": result})
            elif path == "/api/sweep":
                body = self._body()
                family = text(body, "family", "catapult")
                side = _field(body, "side", (int,), 4, "a whole number of values per parameter")
                preset = text(body, "preset", "fast")
                job = self._start_sweep(family, side, preset)
                self._json({"ok": True, "sweep": job.id, "total": job.total})
            else:
                raise RequestRefused(HTTPStatus.NOT_FOUND, f"no such action {_short(path)}")
        self._guard(path, route)

    def _start_run(self, kind: str, work) -> RunJob:
        """Stop the run that is going, if any, and start this one: the page shows one run at a time."""
        with self.server.jobs_lock:
            if self.server.run_job is not None:
                self.server.run_job.cancel()
            self.server.run_job = RunJob(kind, work)
            return self.server.run_job

    def _start_sweep(self, family: str, side: int, preset: str) -> SweepJob:
        from ..designs.registry import DESIGNS

        if family not in DESIGNS:
            raise EditError(f"no design family '{family}' (known: {', '.join(DESIGNS)})")
        if not 2 <= side <= MAX_SWEEP_SIDE:
            raise EditError(f"a coarse sweep takes 2 to {MAX_SWEEP_SIDE} values per parameter, got {side}")
        entry = DESIGNS[family]
        if len(entry.parameters) != 2:
            raise EditError(f"the heatmap needs a family of two parameters; {family} has {len(entry.parameters)}")
        axes = tuple((p.name, [float(v) for v in np.linspace(*p.bounds, side)]) for p in entry.parameters)

        def one(design: dict) -> dict:
            result = evaluate_design(family, design, preset)
            return {"distance_m": result["distance_m"], "error": result["error"]}

        with self.server.jobs_lock:
            if self.server.sweep_job is not None:
                self.server.sweep_job.cancel()
            self.server.sweep_job = SweepJob(family, axes, one)
            return self.server.sweep_job

    def do_OPTIONS(self) -> None:  # noqa: N802
        def preflight() -> None:
            # a CORS preflight is never granted, so a foreign page cannot send JSON at all
            self._check_host()
            raise RequestRefused(HTTPStatus.FORBIDDEN, "cross-origin requests are not allowed: use the editor's page")
        self._guard(self.path, preflight)

    def _guard(self, path: str, action: Callable[[], Any]) -> None:
        """Run a route: a refused request, a refused edit or a pattern that does not build becomes a JSON error."""
        session = self.server.session
        try:
            action()
        except RequestRefused as error:
            self._refuse(error.status, str(error))
        except PathRefused as error:
            self._refuse(HTTPStatus.FORBIDDEN, str(error))
        except EditError as error:
            self._json({"ok": False, "error": str(error), "view": session.view()})
        except PatternError as error:
            self._json({"ok": False, "error": str(error), "problems": _problem_payload(error),
                        "view": session.view()})
        except Exception as error:  # noqa: BLE001 (a bug must still answer, not drop the connection)
            traceback.print_exc(file=sys.stderr)
            # the type only: a message could quote a file the request named
            self._refuse(HTTPStatus.INTERNAL_SERVER_ERROR,
                         f"internal error in {_short(path)}: {type(error).__name__} (see the editor's log)")


def _query_int(query: dict, key: str) -> int:
    value = query.get(key, "0")
    if not (value.isascii() and value.isdigit() and len(value) <= 9):
        raise RequestRefused(HTTPStatus.BAD_REQUEST, f"bad query: '{key}' must be a whole number")
    return int(value)


def _choices() -> dict:
    """The names the page offers in its menus, from their one home each."""
    from ..designs.registry import DESIGNS
    from ..model.presets import PRESETS as ACCURACY
    from ..motors.dynamixel import MODEL_NAMES
    from ..pattern.materials import PRESETS as MATERIALS
    from ..pattern.simulation_section import RULES
    from ..pattern.tasks import TASK_KINDS
    from ..pattern.types import CONTACT_PAIRS
    from .session import PROFILE_PRESETS

    return {
        "ok": True, "motor_models": list(MODEL_NAMES), "task_kinds": list(TASK_KINDS),
        "contact_pairs": list(CONTACT_PAIRS), "accuracy_presets": list(ACCURACY),
        "profile_presets": list(PROFILE_PRESETS),
        "simulation": [{"key": key, "kind": rule.kind, "choices": list(rule.choices), "why": rule.why}
                       for key, rule in RULES.items()],
        "materials": {name: {"areal_density": m.material.areal_density, "young": m.material.young,
                             "poisson": m.material.poisson, "thickness": m.material.thickness,
                             "loss_factor": m.material.loss_factor, "source": m.source}
                      for name, m in MATERIALS.items()},
        "designs": {name: {"parameters": [{"name": p.name, "default": p.default, "bounds": list(p.bounds),
                                           "unit": p.unit, "description": p.description} for p in f.parameters]}
                    for name, f in DESIGNS.items()},
    }


def _xy(body: dict) -> dict:
    return {"x": body.get("x"), "y": body.get("y")}


def serve_in_thread(session: EditorSession, port: int = 0, root: str | Path | None = None,
                    library: tuple[str | Path, ...] = ()) -> tuple[EditorServer, threading.Thread]:
    """Start a server (port 0: a free one) in a daemon thread; stop it with ``server.shutdown()``."""
    server = EditorServer(session, port, root=root, library=library)
    thread = threading.Thread(target=server.serve_forever, name="origami-gui", daemon=True)
    thread.start()
    return server, thread
