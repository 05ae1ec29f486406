"""An OpenAI-compatible chat server on 127.0.0.1 backed by the offline reasoner.

It fails every other request with HTTP 500, so a client with no retries hands every other
decision to the policy's deterministic fallback.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from strive.protocols import VLMRequest
from strive.vlm import OfflineReasoner


class FlakyServer:
    def __init__(self) -> None:
        self.calls = 0
        self.failures = 0
        self._lock = threading.Lock()
        self._reasoner = OfflineReasoner()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:
                pass

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers.get("Content-Length", "0"))))
                with server._lock:
                    server.calls += 1
                    fail = server.calls % 2 == 1
                    if fail:
                        server.failures += 1
                if fail:
                    payload = b'{"error": {"message": "injected failure"}}'
                    self.send_response(500)
                else:
                    payload = json.dumps(server._answer(body)).encode()
                    self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(payload)))
                self.end_headers()
                self.wfile.write(payload)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        host, port = self.httpd.server_address[:2]
        return f"http://{host}:{port}/v1"

    def _answer(self, body: dict[str, Any]) -> dict[str, Any]:
        system, user = "", ""
        for m in body.get("messages", []):
            content = m.get("content")
            text = (
                content
                if isinstance(content, str)
                else " ".join(part.get("text", "") for part in content if isinstance(part, dict))
            )
            if m.get("role") == "system":
                system = text
            elif m.get("role") == "user":
                user = text
        # the offline reasoner recognises the question by its system prompt
        reply = self._reasoner.complete(VLMRequest(system=system, user=user))
        return {
            "id": "chatcmpl-flaky",
            "object": "chat.completion",
            "created": 0,
            "model": body.get("model", "flaky"),
            "choices": [
                {
                    "index": 0,
                    "message": {"role": "assistant", "content": reply.text},
                    "finish_reason": "stop",
                }
            ],
            "usage": {
                "prompt_tokens": reply.prompt_tokens,
                "completion_tokens": reply.completion_tokens,
                "total_tokens": reply.prompt_tokens + reply.completion_tokens,
            },
        }


@contextmanager
def flaky_server() -> Iterator[FlakyServer]:
    s = FlakyServer()
    s.thread.start()
    try:
        yield s
    finally:
        s.httpd.shutdown()
        s.httpd.server_close()
