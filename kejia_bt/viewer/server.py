"""The viewer's server: one page on 127.0.0.1, the record as JSON, the live run over a WebSocket.

``kejia view EPISODE`` serves ``/`` (the page, its script and style inlined) and
``/episode.json`` (the record's lines); ``kejia run ... --view`` serves the same page, which
opens ``/live``: a WebSocket (RFC 6455, text frames from the server only) that sends the lines
written so far and then each new batch as a JSON array. :func:`export_html` writes the page with
the record inside it: one file that works offline. Nothing is fetched from anywhere else: the
page's JavaScript (``static/viewer.js``) is the project's own and uses no library.
"""

from __future__ import annotations

import base64
import contextlib
import hashlib
import http.server
import json
import queue
import socket
import struct
import threading
from pathlib import Path
from typing import Any

from kejia_bt.errors import KejiaError

STATIC = Path(__file__).with_name("static")
HOST = "127.0.0.1"
_WS_GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"


def _embedded_json(value: Any) -> str:
    """JSON that can sit inside a ``<script>`` element (no ``</script>`` can end it early)."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/").replace("<!--", "<\\!--")


def page(title: str, source: dict[str, str], lines: list[dict[str, Any]] | None = None) -> str:
    """The viewer's HTML: ``source`` says where the record comes from (embedded, fetch, live)."""
    from html import escape

    template = (STATIC / "index.html").read_text(encoding="utf-8")
    parts = {
        "__CSS__": (STATIC / "viewer.css").read_text(encoding="utf-8"),
        "__JS__": (STATIC / "viewer.js").read_text(encoding="utf-8").replace("</script", "<\\/script"),
        "__DATA__": _embedded_json(lines or []),
        "__SOURCE__": _embedded_json(source),
        "__TITLE__": escape(title),
    }
    out = template
    for key in ("__TITLE__", "__SOURCE__", "__CSS__", "__DATA__", "__JS__"):  # the record last-but-one: it is data
        out = out.replace(key, parts[key])
    return out


def export_html(episode, path: str | Path) -> Path:
    """Write one self-contained HTML file of the episode (script, style and record inside)."""
    path = Path(path)
    text = page(f"kejia episode {Path(episode.path).name}", {"mode": "embedded"}, episode.lines)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise KejiaError(f"{path}: cannot be written: {exc.strerror or exc}") from None
    return path


class _Handler(http.server.BaseHTTPRequestHandler):
    server: _HTTPServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # quiet
        pass

    def _send(self, code: int, body: bytes, mime: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", mime)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        viewer: ViewerServer = self.server.viewer
        route = self.path.split("?", 1)[0]
        if route in ("/", "/index.html"):
            self._send(200, viewer.page().encode("utf-8"), "text/html; charset=utf-8")
        elif route == "/episode.json":
            self._send(200, json.dumps(viewer.snapshot(), separators=(",", ":")).encode("utf-8"), "application/json")
        elif route == "/live" and self.headers.get("Upgrade", "").lower() == "websocket":
            self._websocket(viewer)
        else:
            self._send(404, b"not found\n", "text/plain")

    def _websocket(self, viewer: ViewerServer) -> None:
        key = self.headers.get("Sec-WebSocket-Key", "")
        accept = base64.b64encode(hashlib.sha1((key + _WS_GUID).encode("ascii")).digest()).decode("ascii")
        self.send_response(101, "Switching Protocols")
        self.send_header("Upgrade", "websocket")
        self.send_header("Connection", "Upgrade")
        self.send_header("Sec-WebSocket-Accept", accept)
        self.end_headers()
        self.wfile.flush()
        self.close_connection = True
        inbox = viewer.subscribe()
        try:
            while viewer.running:
                try:
                    batch = [inbox.get(timeout=0.25)]
                except queue.Empty:
                    continue
                while True:
                    try:
                        batch.append(inbox.get_nowait())
                    except queue.Empty:
                        break
                if batch[-1] is None:  # the server is stopping
                    batch.pop()
                    if batch:
                        _ws_send(self.wfile, json.dumps(batch, separators=(",", ":")))
                    break
                _ws_send(self.wfile, json.dumps(batch, separators=(",", ":")))
            with contextlib.suppress(OSError):
                self.wfile.write(b"\x88\x00")  # close frame
                self.wfile.flush()
        except (OSError, ValueError):
            pass
        finally:
            viewer.unsubscribe(inbox)


def _ws_send(out, text: str) -> None:
    data = text.encode("utf-8")
    n = len(data)
    if n < 126:
        head = struct.pack("!BB", 0x81, n)
    elif n < 1 << 16:
        head = struct.pack("!BBH", 0x81, 126, n)
    else:
        head = struct.pack("!BBQ", 0x81, 127, n)
    out.write(head + data)
    out.flush()


class _HTTPServer(http.server.ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = False
    viewer: ViewerServer


class ViewerServer:
    """Serves the viewer on ``127.0.0.1:port`` (0: a free port).

    Args:
        episode: a record to show (``kejia view``), or None for a live run (then :meth:`push`
            each line as it is written).
        live: the page opens the WebSocket ``/live`` instead of fetching ``/episode.json``.

    Raises:
        KejiaError: the port is in use or cannot be bound.
    """

    def __init__(self, *, port: int = 8765, episode=None, live: bool = False, title: str = "kejia") -> None:
        self.title = title
        self.live = live
        self.lines: list[dict[str, Any]] = list(episode.lines) if episode is not None else []
        self.lock = threading.Lock()
        self.clients: list[queue.Queue] = []
        self.running = False
        try:
            self.httpd = _HTTPServer((HOST, port), _Handler)
        except OSError as exc:
            if getattr(exc, "errno", None) in (98, 48, 10048):  # EADDRINUSE
                raise KejiaError(f"--port {port}: {HOST}:{port} is in use (give another --port, or --port 0 for a free one)") from None
            raise KejiaError(f"--port {port}: cannot listen on {HOST}:{port}: {exc.strerror or exc}") from None
        self.httpd.viewer = self
        self.port = self.httpd.server_address[1]
        self.thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        return f"http://{HOST}:{self.port}/"

    def page(self) -> str:
        source = {"mode": "live", "url": "/live"} if self.live else {"mode": "fetch", "url": "/episode.json"}
        return page(self.title, source)

    def snapshot(self) -> list[dict[str, Any]]:
        with self.lock:
            return list(self.lines)

    def subscribe(self) -> queue.Queue:
        inbox: queue.Queue = queue.Queue()
        with self.lock:
            for line in self.lines:
                inbox.put(line)
            self.clients.append(inbox)
        return inbox

    def unsubscribe(self, inbox: queue.Queue) -> None:
        with self.lock:
            if inbox in self.clients:
                self.clients.remove(inbox)

    def push(self, line: dict[str, Any]) -> None:
        """A new line of the live run: kept, and sent to every page open."""
        with self.lock:
            self.lines.append(line)
            for inbox in self.clients:
                inbox.put(line)

    def start(self) -> None:
        self.running = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.1},
                                       name="kejia-viewer", daemon=True)
        self.thread.start()

    def wait(self) -> None:
        """Block until interrupted (Ctrl-C)."""
        assert self.thread is not None
        while self.thread.is_alive():
            self.thread.join(0.5)

    def stop(self) -> None:
        if not self.running:
            self.httpd.server_close()
            return
        with self.lock:
            for inbox in self.clients:
                inbox.put(None)
        self.running = False
        self.httpd.shutdown()
        self.httpd.server_close()


def free_port() -> int:
    """A port free on 127.0.0.1 now (for tests)."""
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]
