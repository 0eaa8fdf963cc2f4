"""The viewer's local web server (standard library http.server, bound to 127.0.0.1 unless
told otherwise).  It serves a fixed set of routes and nothing else: the page, its script,
plotly.js from the installed plotly package, and the JSON of the files it was given, by
their index -- never a path from the request, so no request can reach another file.

    /                      the page (static/index.html)
    /app.js                its script
    /plotly.min.js         plotly.js as shipped in the plotly wheel (pinned in requirements.lock)
    /api/files             the file list with errors, and the live status (a measurement's)
    /api/file/K            file K's incidences (view.data)
    /api/events            server-sent events: the version number, each time something changed

Everything else is 404."""
from __future__ import annotations

import json
import re
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path

from .data import ViewFile, file_list_json

STATIC = Path(__file__).with_name("static")
FILE_ROUTE = re.compile(r"/api/file/(\d{1,6})")
EVENT_WAIT_S = 15.0        # a comment line at least this often keeps the event stream open


def plotly_js_path() -> Path:
    """plotly.min.js inside the installed plotly package: served as is, so the page needs no network.
    Served from the package rather than copied into ours, so the lock file's pin is the one version."""
    path = Path(str(resources.files("plotly") / "package_data" / "plotly.min.js"))
    if not path.is_file():
        raise FileNotFoundError(f"{path}: plotly.min.js is missing from the plotly package; "
                                f"expected plotly as pinned in requirements.lock")
    return path


class ViewState:
    """What the page shows: the files and, during a measurement, its status; each change bumps
    `version` and wakes the event streams."""

    def __init__(self, files: list[ViewFile], live: dict | None = None):
        self._cond = threading.Condition()
        self.version = 0
        self.files_version = 0     # bumped only when the files change: a status update reloads no data
        self._set(files, live)

    def _set(self, files, live):
        self.files = list(files)
        self.live = live
        self.file_bytes = [json.dumps({"name": f.name, "error": f.error, "incidences": f.incidences,
                                        "quantity": f.quantity},
                                      allow_nan=False).encode() for f in self.files]
        self.list_bytes = json.dumps({"version": self.version, "files_version": self.files_version,
                                      "files": file_list_json(self.files),
                                      "live": self.live}, allow_nan=False).encode()

    def publish(self, files: list[ViewFile] | None = None, live: dict | None = None) -> None:
        """Replace the files (if given) and the live status; the pages reload what changed."""
        with self._cond:
            self.version += 1
            self.files_version += files is not None
            self._set(self.files if files is None else files, live if live is not None else self.live)
            self._cond.notify_all()

    def wait_change(self, seen: int, timeout: float) -> int:
        """The version, once it differs from `seen` (or after `timeout` seconds)."""
        with self._cond:
            self._cond.wait_for(lambda: self.version != seen, timeout)
            return self.version


def _handler(state: ViewState, log):
    static = {"/": (STATIC / "index.html", "text/html; charset=utf-8"),
              "/index.html": (STATIC / "index.html", "text/html; charset=utf-8"),
              "/app.js": (STATIC / "app.js", "text/javascript; charset=utf-8"),
              "/plotly.min.js": (plotly_js_path(), "text/javascript; charset=utf-8")}

    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, fmt, *args):        # quiet: errors go to `log`, not one line per request
            pass

        def _send(self, code: int, body: bytes, ctype: str) -> None:
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _not_found(self) -> None:
            self._send(404, b"not found: this server serves only its page and the files it was given\n",
                       "text/plain; charset=utf-8")

        def do_GET(self):                          # noqa: N802 (http.server's name)
            route = self.path.split("?", 1)[0]
            if route in static:
                path, ctype = static[route]
                return self._send(200, path.read_bytes(), ctype)
            if route == "/api/files":
                return self._send(200, state.list_bytes, "application/json")
            m = FILE_ROUTE.fullmatch(route)
            if m and int(m.group(1)) < len(state.file_bytes):
                return self._send(200, state.file_bytes[int(m.group(1))], "application/json")
            if route == "/api/events":
                return self._events()
            return self._not_found()

        def _events(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            seen = -1
            try:
                while True:
                    version = state.wait_change(seen, EVENT_WAIT_S) if seen >= 0 else state.version
                    msg = f"data: {json.dumps({'version': version})}\n\n" if version != seen else ": keep-alive\n\n"
                    self.wfile.write(msg.encode())
                    self.wfile.flush()
                    seen = version
            except (BrokenPipeError, ConnectionResetError):
                return                             # the page was closed or reloaded

    return Handler


class ViewServer(ThreadingHTTPServer):
    daemon_threads = True                          # open event streams do not hold up shutdown


def start_server(state: ViewState, host: str = "127.0.0.1", port: int = 0, log=None):
    """(server, thread): serving in a daemon thread; server.server_address has the port chosen."""
    server = ViewServer((host, port), _handler(state, log))
    thread = threading.Thread(target=server.serve_forever, name="gonio-view", daemon=True)
    thread.start()
    return server, thread


def url_of(server) -> str:
    host, port = server.server_address[:2]
    return f"http://{host}:{port}/"


__all__ = ["ViewState", "start_server", "url_of", "plotly_js_path"]
