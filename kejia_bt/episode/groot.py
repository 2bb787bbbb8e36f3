"""A live publisher Groot2 connects to (``kejia run --groot``): BehaviorTree.CPP's Groot2 protocol.

ZeroMQ, as ``groot2_publisher.cpp`` serves it: a REP socket on port 1667 answers requests, a
PUB socket on 1668 is bound (Groot2 subscribes to it for breakpoints, which this publisher does
not offer). Every request is multipart; its first part is the 6-byte header ``<BBI``
(protocol 2, request type, a request id); the reply's first part is that header followed by
16 bytes naming the tree (they change when a replan grows the tree, and Groot2 asks for it
again). Requests answered: ``T`` (FULLTREE: the tree's XML, as in a ``.btlog``) and ``S``
(STATUS: 3 bytes per node, uint16 uid and uint8 status). Any other is answered ``error``.

Both sockets are bound to 127.0.0.1. Groot2's free edition shows trees of up to 20 nodes; the
web viewer (``--view``) has no such limit.
"""

from __future__ import annotations

import struct
import threading

from kejia_bt.episode.btlog import TreeModel
from kejia_bt.errors import KejiaError

PROTOCOL = 2
REQ_PORT, PUB_PORT = 1667, 1668


class GrootPublisher:
    """Serves Groot2's requests from the episode record's lines (add :meth:`line` to a
    recorder's listeners)."""

    def __init__(self, host: str = "127.0.0.1", req_port: int = REQ_PORT, pub_port: int = PUB_PORT) -> None:
        try:
            import zmq
        except ImportError:
            raise KejiaError("--groot needs pyzmq (pip install -e '.[view]')") from None
        self.zmq = zmq
        self.model = TreeModel()
        self.lock = threading.Lock()
        self.context = zmq.Context()
        self.rep = self.context.socket(zmq.REP)
        self.pub = self.context.socket(zmq.PUB)
        for socket, port in ((self.rep, req_port), (self.pub, pub_port)):
            try:
                socket.bind(f"tcp://{host}:{port}")
            except zmq.ZMQError as exc:
                self.close()
                raise KejiaError(f"--groot: port {port} on {host} cannot be used: {exc}") from None
        self.req_port, self.pub_port = req_port, pub_port
        self.running = True
        self.thread = threading.Thread(target=self._serve, name="groot2", daemon=True)
        self.thread.start()

    def attach(self, recorder) -> None:
        with self.lock:
            for line in recorder.lines:
                self.model.line(line)
        recorder.listeners.append(self.line)

    def line(self, line: dict) -> None:
        with self.lock:
            self.model.line(line)

    def tick(self, root) -> None:
        pass  # statuses arrive as Tick lines

    def reply(self, parts: list[bytes]) -> list[bytes]:
        """The reply to one request (its frames)."""
        if not parts or len(parts[0]) < 6:
            return [b"error", b"a request starts with a 6-byte header"]
        _protocol, kind, request_id = struct.unpack("<BBI", parts[0][:6])
        with self.lock:
            header = struct.pack("<BBI", PROTOCOL, kind, request_id) + self.model.tree_uuid()
            if kind == ord("T"):
                return [header, self.model.xml().encode("utf-8")]
            if kind == ord("S"):
                body = b"".join(struct.pack("<HB", uid, self.model.status.get(uid, 0)) for uid in sorted(self.model.nodes))
                return [header, body]
        return [header, b"error"]

    def _serve(self) -> None:
        zmq = self.zmq
        poller = zmq.Poller()
        poller.register(self.rep, zmq.POLLIN)
        while self.running:
            try:
                if not dict(poller.poll(100)):
                    continue
                self.rep.send_multipart(self.reply(self.rep.recv_multipart()))
            except zmq.ZMQError:
                return

    def close(self) -> None:
        self.running = False
        thread = getattr(self, "thread", None)
        if thread is not None:
            thread.join(timeout=1)
        for socket in (getattr(self, "rep", None), getattr(self, "pub", None)):
            if socket is not None:
                socket.close(linger=0)
        self.context.term()
