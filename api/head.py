"""HEAD on the API: answered as GET would be, headers only.

FastAPI's GET routes take no HEAD, so a HEAD fell through to the dashboard's files and was a
404 for things that exist; a monitor or proxy that probes with HEAD was told they did not.
"""

from __future__ import annotations


class HeadAsGet:
    """ASGI middleware: a HEAD on ``/v1/`` runs the GET route and sends its status and
    headers (Content-Length included) without the body. Once the headers are out the route
    reads a disconnect, so a streamed response (a job's events) ends at once."""

    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or scope["method"] != "HEAD" or not scope["path"].startswith("/v1/"):
            await self.app(scope, receive, send)
            return
        sent = False

        async def headers_only(message):
            nonlocal sent
            if message["type"] == "http.response.start":
                await send(message)
            elif message["type"] == "http.response.body" and not sent:
                sent = True
                await send({"type": "http.response.body", "body": b"", "more_body": False})

        async def until_sent():
            return {"type": "http.disconnect"} if sent else await receive()

        await self.app({**scope, "method": "GET"}, until_sent, headers_only)
