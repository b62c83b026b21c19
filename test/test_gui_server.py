"""The editor's HTTP shell over raw sockets: who may drive it, where it may write, and bodies it must survive.

Every refused request must get a status and a one-line JSON error, keep the connection long enough
to deliver them, and leave the document (and the disk) exactly as they were.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import socket
import time
from pathlib import Path

import pytest

from origami_ros.gui.server import EditorServer, serve_in_thread
from origami_ros.gui.session import EditorSession
from origami_ros.resources import patterns_dir

pytestmark = pytest.mark.timeout(60)

# A ROS parameter file and a FOLD file whose contents must never come back in an error.
SECRET = "hunter2-do-not-echo"
ROS_CONFIG = f"sim_node:\n  ros__parameters:\n    api_token: {SECRET}\nformat: {SECRET}-format\n"
FOLD_WITH_SECRET = json.dumps({"file_spec": 1.1, "vertices_coords": [[0, 0]], SECRET: SECRET})


@dataclasses.dataclass
class Reply:
    status: int
    headers: dict[str, str]
    body: bytes

    def error(self) -> str:
        """The one-line JSON error the server must give for every refusal."""
        assert self.headers.get("content-type", "").startswith("application/json"), self.headers
        payload = json.loads(self.body)
        assert payload["ok"] is False and isinstance(payload["error"], str), payload
        assert "\n" not in payload["error"], f"not one line: {payload['error']!r}"
        return payload["error"]


@dataclasses.dataclass
class Editor:
    server: EditorServer
    session: EditorSession
    root: Path
    outside: Path

    @property
    def port(self) -> int:
        return self.server.server_address[1]

    @property
    def host(self) -> str:
        return f"127.0.0.1:{self.port}"

    def snapshot(self) -> tuple:
        s = self.session
        return copy.deepcopy(s.doc), s.path, len(s.undo_stack), len(s.redo_stack)

    def files(self) -> set[Path]:
        return {p for d in (self.root, self.outside) for p in d.rglob("*")}


def raw(editor: Editor, data: bytes, *, close_write: bool = True, timeout_s: float = 10.0) -> Reply:
    """Send ``data`` as it is on a fresh connection and read the whole reply (the server closes after it).

    A connection the server drops, resets or leaves hanging fails the test here, saying so.
    """
    with socket.create_connection(("127.0.0.1", editor.port), timeout=timeout_s) as sock:
        sock.sendall(data)
        if close_write:
            sock.shutdown(socket.SHUT_WR)
        chunks = []
        try:
            while chunk := sock.recv(65536):
                chunks.append(chunk)
        except ConnectionResetError:
            pass
        except TimeoutError:
            pytest.fail(f"no reply within {timeout_s} s: the handler blocked")
    reply = b"".join(chunks)
    assert reply, "the server dropped the connection without a reply"
    head, _, body = reply.partition(b"\r\n\r\n")
    status_line, *header_lines = head.decode("latin-1").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, v in (h.split(":", 1) for h in header_lines)}
    return Reply(int(status_line.split()[1]), headers, body)


def request(editor: Editor, method: str, path: str, body: bytes = b"", *, host: str | None = None,
            content_type: str | None = "application/json", extra: dict[str, str] | None = None,
            content_length: str | None = None, **kwargs) -> Reply:
    headers = {"Host": editor.host if host is None else host}
    if content_type is not None:
        headers["Content-Type"] = content_type
    if method == "POST":
        headers["Content-Length"] = str(len(body)) if content_length is None else content_length
    headers.update(extra or {})
    head = f"{method} {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in headers.items()) + "\r\n"
    return raw(editor, head.encode("latin-1") + body, **kwargs)


def post(editor: Editor, path: str, payload: dict, **kwargs) -> Reply:
    return request(editor, "POST", path, json.dumps(payload).encode(), **kwargs)


@pytest.fixture
def editor(tmp_path, monkeypatch):
    """A server started in ``root`` (its working directory, so the default root), with one key point drawn."""
    root, outside = tmp_path / "root", tmp_path / "outside"
    root.mkdir()
    outside.mkdir()
    monkeypatch.chdir(root)
    session = EditorSession()
    session.apply("add_key_point", {"x": 0.01, "y": 0.02})
    server, thread = serve_in_thread(session, 0)
    server.read_timeout_s = 1.0  # the short-body test waits this long
    try:
        yield Editor(server, session, root, outside)
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


@pytest.fixture
def unchanged(editor):
    """Asserts after the test that no refused request changed the document or wrote a file, and the server still answers."""
    before, files = editor.snapshot(), editor.files()
    yield editor
    assert editor.snapshot() == before, "a refused request changed the document"
    assert editor.files() == files, "a refused request wrote a file"
    state = request(editor, "GET", "/api/state", content_type=None)
    assert state.status == 200 and json.loads(state.body)["doc"]["key_points"][0]["name"] == "a"


UPLOAD = {"filename": "evil.yaml", "text": (patterns_dir() / "catapult.yaml").read_text()}


# ----------------------------------------------------------------------------- who may drive it
@pytest.mark.parametrize("host", ["evil.example", f"evil.example:{{port}}", "127.0.0.1:1", "127.0.0.1", ""])
def test_a_foreign_host_is_refused(unchanged, host):
    editor = unchanged
    host = host.format(port=editor.port)
    for method, path, body in [("POST", "/api/open_text", json.dumps(UPLOAD).encode()),
                               ("GET", "/api/state", b""), ("GET", "/api/yaml", b""), ("GET", "/", b"")]:
        reply = request(editor, method, path, body, host=host)
        assert reply.status == 403, (method, path, reply)
        assert "Host" in reply.error()
        assert b"key_points" not in reply.body  # a DNS-rebinding page reads nothing of the document


@pytest.mark.parametrize("host", ["127.0.0.1:{port}", "localhost:{port}", "LOCALHOST:{port}"])
def test_the_editors_own_host_names_are_served(editor, host):
    reply = request(editor, "GET", "/api/state", content_type=None, host=host.format(port=editor.port))
    assert reply.status == 200 and json.loads(reply.body)["doc"]["key_points"]


@pytest.mark.parametrize("origin", ["http://evil.example", "null", "http://127.0.0.1:1", "https://127.0.0.1:{port}",
                                    "http://127.0.0.1:{port}.evil.example", "http://localhost.evil.example:{port}"])
@pytest.mark.parametrize("path", ["/api/open_text", "/api/save", "/api/export_mjcf", "/api/command"])
def test_a_foreign_origin_is_refused(unchanged, origin, path):
    editor = unchanged
    payload = {**UPLOAD, "path": "pwned.yaml", "op": "new", "args": {}}
    reply = post(editor, path, payload, extra={"Origin": origin.format(port=editor.port)})
    assert reply.status == 403, reply
    assert "Origin" in reply.error()


def test_a_cross_site_fetch_without_origin_is_refused(unchanged):
    reply = post(unchanged, "/api/command", {"op": "new", "args": {}}, extra={"Sec-Fetch-Site": "cross-site"})
    assert reply.status == 403 and "Sec-Fetch-Site" in reply.error()


@pytest.mark.parametrize("origin", ["http://127.0.0.1:{port}", "http://localhost:{port}", None])
def test_the_editors_own_origin_and_scripts_without_one_may_edit(editor, origin):
    extra = {"Origin": origin.format(port=editor.port), "Sec-Fetch-Site": "same-origin"} if origin else {}
    reply = post(editor, "/api/command", {"op": "add_key_point", "args": {"x": 0.05, "y": 0.0}}, extra=extra)
    assert reply.status == 200 and json.loads(reply.body)["ok"]
    assert [k["name"] for k in editor.session.doc["key_points"]] == ["a", "b"]


def test_a_cors_preflight_is_never_granted(unchanged):
    reply = request(unchanged, "OPTIONS", "/api/open_text", content_type=None,
                    extra={"Origin": "http://evil.example", "Access-Control-Request-Method": "POST",
                           "Access-Control-Request-Headers": "content-type"})
    assert reply.status == 403 and "cross-origin" in reply.error()
    assert not any(name.startswith("access-control-") for name in reply.headers)


@pytest.mark.parametrize("content_type", ["text/plain", "text/plain;charset=UTF-8", "application/x-www-form-urlencoded",
                                          "multipart/form-data; boundary=x", "application/jsonp", None])
def test_only_json_posts_are_accepted(unchanged, content_type):
    reply = request(unchanged, "POST", "/api/open_text", json.dumps(UPLOAD).encode(), content_type=content_type)
    assert reply.status == 415, reply
    assert "application/json" in reply.error()


def test_the_page_may_not_be_framed(editor):
    reply = request(editor, "GET", "/", content_type=None)
    assert reply.status == 200
    assert reply.headers["x-frame-options"] == "DENY"
    assert "frame-ancestors 'none'" in reply.headers["content-security-policy"]
    assert reply.headers["x-content-type-options"] == "nosniff"


# ----------------------------------------------------------------------------- where it may write and read
def _escapes(editor: Editor, name: str) -> list[str]:
    """Ways to name a file outside the root: ``..``, an absolute path, a symlink inside the root pointing out."""
    (editor.root / "link").symlink_to(editor.outside, target_is_directory=True)
    return [f"../outside/{name}", str(editor.outside / name), f"link/{name}", f"sub/../../outside/{name}"]


@pytest.mark.parametrize("route, name", [("/api/save", "pwned.yaml"), ("/api/export_mjcf", "pwned.xml")])
def test_save_and_export_stay_inside_the_root(editor, route, name):
    editor.session.open("catapult")  # a pattern that builds, so export could write
    before = editor.snapshot()
    for path in _escapes(editor, name):
        reply = post(editor, route, {"path": path})
        assert reply.status == 403, (path, reply)
        error = reply.error()
        assert path in error and "outside" in error, error
    assert not list(editor.outside.iterdir()), "a file was written outside the root"
    assert editor.snapshot() == before


def test_open_stays_inside_the_root(editor):
    (editor.outside / "p.yaml").write_text((patterns_dir() / "catapult.yaml").read_text())
    before = editor.snapshot()
    for path in _escapes(editor, "p.yaml") + ["/etc/passwd"]:
        reply = post(editor, "/api/open", {"path": path})
        assert reply.status == 403, (path, reply)
        assert path in reply.error() and "outside" in reply.error()
    assert editor.snapshot() == before


def test_inside_the_root_open_save_and_export_work(editor):
    for path in ["catapult", str(patterns_dir() / "catapult.yaml")]:  # built-in examples: by name only
        reply = post(editor, "/api/open", {"path": path})
        if path == "catapult":
            assert reply.status == 200 and json.loads(reply.body)["ok"], reply
        else:
            assert reply.status == 403
    for route, path in [("/api/save", "sub/mine.yaml"), ("/api/save", str(editor.root / "abs.yaml")),
                        ("/api/export_mjcf", "out/model.xml")]:
        reply = post(editor, route, {"path": path})
        assert reply.status == 200 and json.loads(reply.body)["ok"], (route, reply)
    reply = post(editor, "/api/save", {"path": "sub/mine.yaml"})  # overwriting our own pattern file is fine
    assert reply.status == 200 and json.loads(reply.body)["ok"], reply
    assert (editor.root / "sub/mine.yaml").read_text().startswith("format: origami_ros/pattern@1")
    assert "<mujoco" in (editor.root / "out/model.xml").read_text()
    assert post(editor, "/api/open", {"path": "sub/mine.yaml"}).status == 200


def test_save_and_export_do_not_overwrite_foreign_files_or_write_hidden_ones(editor):
    editor.session.open("catapult")
    (editor.root / "config").mkdir()
    ros_config = editor.root / "config" / "sim.yaml"
    ros_config.write_text(ROS_CONFIG)
    manifest = editor.root / "package.xml"
    manifest.write_text('<?xml version="1.0"?>\n<package format="3"><name>x</name></package>\n')
    before = editor.snapshot()
    for route, path in [("/api/save", "config/sim.yaml"), ("/api/export_mjcf", "package.xml"),
                        ("/api/save", ".github/workflows/ci.yml"), ("/api/save", ".gitlab-ci.yml"),
                        ("/api/export_mjcf", ".ci/model.xml")]:
        reply = post(editor, route, {"path": path})
        assert reply.status == 403, (path, reply)
        assert path in reply.error() and SECRET not in reply.error()
    assert ros_config.read_text() == ROS_CONFIG and "<package" in manifest.read_text()
    assert not (editor.root / ".github").exists() and not (editor.root / ".gitlab-ci.yml").exists()
    assert not (editor.root / ".ci").exists()
    assert editor.snapshot() == before


@pytest.mark.parametrize("route, suffix", [("/api/open", ".yaml"), ("/api/save", ".yaml"), ("/api/export_mjcf", ".xml")])
@pytest.mark.parametrize("stem", ["a\u0000b", "x" * 5000, "x" * 300, "d/" * 600])
def test_unusable_paths_are_refused_in_one_line(unchanged, route, suffix, stem):
    reply = post(unchanged, route, {"path": stem + suffix})
    assert reply.status == 200 and len(reply.error()) < 1200  # a refused edit, shown as the page shows one


@pytest.mark.parametrize("name, text", [("sim.yaml", ROS_CONFIG), ("broken.yaml", f"{SECRET}: [1\n"),
                                        ("list.yaml", f"- {SECRET}\n"), ("x.fold", FOLD_WITH_SECRET),
                                        ("x.svg", f"<svg><{SECRET}/></svg>")])
def test_open_errors_name_the_file_and_echo_none_of_it(editor, name, text):
    (editor.root / name).write_text(text)
    before = editor.snapshot()
    reply = post(editor, "/api/open", {"path": name})
    error = reply.error()
    assert name in error
    assert SECRET not in error and "ros__parameters" not in error and "sim_node" not in error, error
    assert SECRET.encode() not in reply.body
    assert editor.snapshot() == before


# ----------------------------------------------------------------------------- bodies it must survive
@pytest.mark.parametrize("length, status", [("abc", 400), ("-1", 400), ("1e3", 400), ("+12", 400),
                                            ("99999999999", 413), ("9" * 5000, 413)])
def test_a_bad_content_length_is_refused(unchanged, length, status):
    started = time.monotonic()
    reply = request(unchanged, "POST", "/api/open_text", json.dumps(UPLOAD).encode(), content_length=length)
    assert reply.status == status, reply
    assert "Content-Length" in reply.error()
    assert time.monotonic() - started < 5


def test_a_body_over_the_limit_is_refused(unchanged, monkeypatch):
    import origami_ros.gui.server as server_module

    monkeypatch.setattr(server_module, "MAX_BODY", 1000)
    reply = request(unchanged, "POST", "/api/open_text", json.dumps(UPLOAD).encode())
    assert reply.status == 413 and "1000" in reply.error()


@pytest.mark.parametrize("body", [b"\xff\xfe\x00binary\x80" * 10, b'{"op": "new", "args": {"name": "\xe9"}}'])
def test_a_body_that_is_not_utf8_is_refused(unchanged, body):
    reply = request(unchanged, "POST", "/api/command", body)
    assert reply.status == 400 and "UTF-8" in reply.error()


@pytest.mark.parametrize("body", [
    '{"op": "add_key_point", "args": {"x": ' + "1" * 5000 + ', "y": 0}}',  # past Python's int-string limit
    '{"op": "add_key_point", "args": {"x": ' + "1" * 400 + ', "y": 0}}',  # too large for a float
    '{"op": "update_object", "args": {"name": "x", "mass": ' + "9" * 4000 + '}}',
])
def test_huge_integers_are_refused(unchanged, body):
    reply = request(unchanged, "POST", "/api/command", body.encode())
    assert reply.status == 400 and "number" in reply.error()


@pytest.mark.parametrize("route, body", [
    *[(route, body) for route in ("/api/command", "/api/save", "/api/open", "/api/open_text")
      for body in (b"{not json", b"[1, 2]", b'"text"', b"[" * 100_000 + b"]" * 100_000)],
    ("/api/command", b'{"op": "add_key_point", "args": 5}'), ("/api/command", b'{"op": "add_key_point", "args": ["xy"]}'),
    ("/api/command", b'{"op": 7, "args": {}}'), ("/api/save", b'{"path": ["a"]}'), ("/api/open", b'{"path": 5}'),
    ("/api/export_mjcf", b'{"path": {"a": 1}}'), ("/api/open_text", b'{"filename": "a.yaml", "text": 5}'),
    ("/api/run", b'{"seconds": "abc"}'), ("/api/fold", b'{"percent": [50]}'), ("/api/sweep", b'{"side": 2.5}'),
])
def test_malformed_json_is_refused(unchanged, route, body):
    reply = request(unchanged, "POST", route, body)
    assert reply.status == 400, (route, body[:40], reply)
    reply.error()


def test_a_body_shorter_than_its_length_times_out(unchanged):
    started = time.monotonic()
    reply = request(unchanged, "POST", "/api/open_text", b'{"filename": ', content_length="100", close_write=False)
    assert reply.status == 408 and "Content-Length" in reply.error()
    assert time.monotonic() - started < 5


def test_a_body_cut_short_by_the_client_is_refused(unchanged):
    reply = request(unchanged, "POST", "/api/open_text", b'{"filename": ', content_length="100")
    assert reply.status == 400 and "Content-Length" in reply.error()


def test_an_unexpected_failure_is_a_json_500_not_a_dropped_connection(unchanged, monkeypatch):
    def boom(self, *args, **kwargs):
        raise RuntimeError("simulated bug")

    monkeypatch.setattr(EditorSession, "runnable_pattern", boom)
    reply = post(unchanged, "/api/run", {"seconds": 1})
    assert reply.status == 500 and "/api/run" in reply.error() and "RuntimeError" in reply.error()
