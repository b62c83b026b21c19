"""`origami gui`: the crease-pattern editor (``origami_ros.gui``) on 127.0.0.1."""

from __future__ import annotations

import argparse
import sys

from . import values


def cmd_gui(args: argparse.Namespace) -> int:
    """Serve the crease-pattern editor on 127.0.0.1 until interrupted."""
    from ..gui.server import EditorServer
    from ..gui.session import EditError, EditorSession

    try:
        session = EditorSession.from_file(args.pattern) if args.pattern else EditorSession()
    except EditError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    try:
        server = EditorServer(session, args.port, quiet=not args.verbose, root=args.root,
                              library=tuple(args.library))
    except EditError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        print(f"error: cannot listen on 127.0.0.1:{args.port}: {error.strerror or error} (try --port 0)",
              file=sys.stderr)
        return 2
    print(f"origami editor at {server.url}  (Ctrl+C stops it)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add gui to the ``origami`` parser."""
    p = sub.add_parser("gui", help="design a mechanism in the browser: draw it, edit every section, watch it "
                                   "move in 3D, fold it, explore a design (served on 127.0.0.1)")
    p.add_argument("pattern", nargs="?", help="a pattern file or built-in example to open (default: a new one)")
    p.add_argument("--port", type=values.TCP_PORT, default=8765, help="port on 127.0.0.1 (default 8765; 0 picks a free one)")
    p.add_argument("--root", default=".",
                   help="the folder open, save and export are confined to (default: the current one)")
    p.add_argument("--library", action="append", default=[], metavar="DIR",
                   help="a folder of pattern files (.yaml, .fold, .svg) the start page lists beside the "
                        "built-in examples, e.g. a crease-pattern corpus; may be given more than once")
    p.add_argument("--verbose", action="store_true", help="log every request")
    p.set_defaults(func=cmd_gui)
