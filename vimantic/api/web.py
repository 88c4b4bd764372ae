"""The web page: `GET /` and its static files under `GET /web/...`, shipped inside the package (no build step).

The page (`vimantic/web/`) is plain ES modules, SVG and CSS; it talks to the same HTTP API as any client and
follows the map live over `WS /maps/{map}/events` (`vimantic.api.events`).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import Response

from kb.errors import NotFound

router = APIRouter(tags=["web"])

WEB_DIR = Path(str(files("vimantic").joinpath("web"))).resolve()
CONTENT_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
    ".png": "image/png",
    ".ico": "image/x-icon",
    ".txt": "text/plain; charset=utf-8",
}
# The files change with the package, not while it runs; `no-cache` makes the browser revalidate after an upgrade.
HEADERS = {"Cache-Control": "no-cache", "X-Content-Type-Options": "nosniff"}


def web_file(relative: str) -> Path:
    """The packaged file at `relative` under the web directory.

    Raises:
        NotFound: no such file, a hidden file, a type the page does not use, or a path leading outside.
    """
    path = (WEB_DIR / relative).resolve()
    if (
        not path.is_relative_to(WEB_DIR)
        or any(part.startswith(".") for part in path.relative_to(WEB_DIR).parts)
        or path.suffix not in CONTENT_TYPES
        or not path.is_file()
    ):
        raise NotFound(f"the web page has no file {relative!r}")
    return path


def _serve(relative: str) -> Response:
    path = web_file(relative)
    return Response(path.read_bytes(), media_type=CONTENT_TYPES[path.suffix], headers=HEADERS)


@router.get("/", include_in_schema=False)
def index() -> Response:
    """The map viewer."""
    return _serve("index.html")


@router.get("/web/{relative:path}", include_in_schema=False)
def static(relative: str) -> Response:
    return _serve(relative)
