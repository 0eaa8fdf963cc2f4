"""`gonio view FILE...`: read the files, say in the terminal which could not be read (the page
says it too), serve the page until Ctrl-C."""
from __future__ import annotations

import sys
import threading

from .data import load_view_files
from .server import ViewState, start_server, url_of


def _check_port(port: int) -> None:
    if not 0 <= port <= 65535:
        raise ValueError(f"--port {port}: expected 0..65535 (0: any free port)")


def serve(state: ViewState, host: str, port: int):
    """(server, thread) listening on host:port, with a usage error if it cannot listen."""
    _check_port(port)
    try:
        return start_server(state, host, port)
    except OSError as e:
        raise ValueError(f"cannot listen on {host}:{port} ({e.strerror or e}); expected a free port "
                         f"(--port 0 picks any)") from e


def run_view(args) -> int:
    _check_port(args.port)
    files = load_view_files(args.files, getattr(args, "fit", None))
    for f in files:
        if f.error:
            print(f"gonio view: error: {f.error}", file=sys.stderr, flush=True)
    server, _ = serve(ViewState(files), args.host, args.port)
    url = url_of(server)
    good = sum(f.error is None for f in files)
    print(f"gonio view: {good} of {len(files)} files at {url} (Ctrl-C to stop)", flush=True)
    if args.open:
        import webbrowser
        webbrowser.open(url)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        pass
    finally:
        server.shutdown()
        server.server_close()
    return 0


def start_live_view(raw_path, port: int, say=print):
    """A LiveRun for `gonio measure --view`, its page served on 127.0.0.1:port."""
    from .live import LiveRun
    state = ViewState([])
    live = LiveRun(state, str(raw_path))
    live.server, _ = serve(state, "127.0.0.1", port)
    live.url = url_of(live.server)
    say(f"live page of the run at {live.url}")
    return live
