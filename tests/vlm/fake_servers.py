"""Real HTTP servers on 127.0.0.1 that speak the OpenAI and Gemini wire formats, with faults.

Each server pops one scripted action per POST; when the script is empty it answers with
``default_text``. Actions:

* ``("status", code, retry_after)`` - an error status (``retry_after`` header when not None);
* ``("stall", seconds)`` - sleep before answering (past the client's timeout);
* ``("truncate",)`` - a 200 whose body stops halfway (Content-Length promises the whole);
* ``("text", text)`` - a normal answer whose message text is ``text``.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Literal

Wire = Literal["openai", "gemini"]

#: Default reply of the servers: a valid next-room answer.
ROOM_REPLY = '{"steps": "think", "final_answer": 1, "reason": "bedroom things"}'
#: The API key the tests set; it must never appear in logs, errors or files.
SECRET = "sk-test-SECRET-0123456789abcdef"


class FakeServer:
    def __init__(self, wire: Wire, *, default_text: str, model: str = "fake-model-001") -> None:
        self.wire = wire
        self.default_text = default_text
        self.model = model
        self.script: list[tuple[Any, ...]] = []
        self.send_usage = True
        self.requests: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:  # silence stderr
                pass

            def do_POST(self) -> None:
                n = int(self.headers.get("Content-Length", "0"))
                raw = self.rfile.read(n)
                try:
                    body = json.loads(raw)
                except json.JSONDecodeError:
                    body = None
                with server._lock:
                    server.requests.append(
                        {"path": self.path, "headers": dict(self.headers), "body": body}
                    )
                    action = server.script.pop(0) if server.script else ("text", None)
                server._answer(self, action)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.httpd.block_on_close = False
        self._thread = threading.Thread(
            target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True
        )

    @property
    def base_url(self) -> str:
        host, port = self.httpd.server_address[:2]
        root = f"http://{host}:{port}"
        return root + "/v1" if self.wire == "openai" else root

    def _payload(self, text: str) -> dict[str, Any]:
        body = self._full_payload(text)
        if not self.send_usage:
            body.pop("usage", None)
            body.pop("usageMetadata", None)
        return body

    def _full_payload(self, text: str) -> dict[str, Any]:
        if self.wire == "openai":
            return {
                "id": "chatcmpl-1",
                "object": "chat.completion",
                "created": 0,
                "model": self.model,
                "choices": [
                    {
                        "index": 0,
                        "message": {"role": "assistant", "content": text},
                        "finish_reason": "stop",
                    }
                ],
                "usage": {"prompt_tokens": 123, "completion_tokens": 45, "total_tokens": 168},
            }
        return {
            "candidates": [
                {"content": {"role": "model", "parts": [{"text": text}]}, "finishReason": "STOP"}
            ],
            "usageMetadata": {
                "promptTokenCount": 123,
                "candidatesTokenCount": 45,
                "totalTokenCount": 168,
            },
            "modelVersion": self.model,
        }

    def _answer(self, h: BaseHTTPRequestHandler, action: tuple[Any, ...]) -> None:
        kind = action[0]
        try:
            if kind == "status":
                code, retry_after = action[1], action[2]
                body = json.dumps(
                    {"error": {"code": code, "message": f"fault {code}", "status": "FAULT"}}
                ).encode()
                h.send_response(code)
                h.send_header("Content-Type", "application/json")
                h.send_header("Content-Length", str(len(body)))
                if retry_after is not None:
                    h.send_header("Retry-After", str(retry_after))
                h.end_headers()
                h.wfile.write(body)
                return
            if kind == "stall":
                time.sleep(action[1])
                kind, action = "text", ("text", None)
            text = action[1] if len(action) > 1 and action[1] is not None else self.default_text
            body = json.dumps(self._payload(text)).encode()
            h.send_response(200)
            h.send_header("Content-Type", "application/json")
            h.send_header("Content-Length", str(len(body)))
            h.end_headers()
            if kind == "truncate":
                h.wfile.write(body[: len(body) // 2])
                h.wfile.flush()
                h.close_connection = True
                h.connection.shutdown(socket.SHUT_RDWR)
                return
            h.wfile.write(body)
        except (BrokenPipeError, ConnectionResetError, OSError):
            pass

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@contextmanager
def serve(wire: Wire, *, default_text: str) -> Iterator[FakeServer]:
    server = FakeServer(wire, default_text=default_text)
    server.start()
    try:
        yield server
    finally:
        server.stop()
