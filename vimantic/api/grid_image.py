"""The occupancy grid of a map drawn for the web page: `GET /maps/{map}/grid.png`.

The grid is stored as the PGM a robot's map_server uses (`queries.navigation`); browsers draw no PGM, so it is
sent as a grey-and-alpha PNG: occupied cells dark, free cells transparent, unknown cells a light veil, classified
with the grid's own thresholds as map_server does (trinary: occupancy = (maxval - value) / maxval, or value /
maxval when `negate`). Row 0 is the image's top edge, as in the PGM. The PNG is encoded here with zlib alone.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
from fastapi import APIRouter, Depends, Request
from fastapi.responses import Response

from kb.errors import NotFound
from queries.explain import Trace
from queries.map_facts import require_map
from queries.navigation import parse_pgm, read_grid_info
from queries.navigation.grid_store import read_grid_image
from vimantic.api.deps import get_service
from vimantic.api.maps import MapId
from vimantic.service import Service

router = APIRouter(tags=["navigation"])

OCCUPIED = (40, 230)
"""Grey level and alpha of an occupied cell."""
UNKNOWN = (200, 90)
FREE = (255, 0)


def encode_png(grey_alpha: np.ndarray) -> bytes:
    """An 8-bit grey-and-alpha PNG (colour type 4) of an (height, width, 2) uint8 array (RFC 2083)."""
    height, width = grey_alpha.shape[:2]
    rows = np.zeros((height, 1 + 2 * width), dtype=np.uint8)  # filter byte 0 (None) before each row
    rows[:, 1:] = grey_alpha.reshape(height, 2 * width)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 4, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows.tobytes(), 6)) + chunk(b"IEND", b"")


def grid_picture(pixels: np.ndarray, maxval: int, negate: bool, occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """Grey and alpha per cell of a PGM raster, by occupancy class."""
    values = pixels.astype(np.float64) / maxval
    occupancy = values if negate else 1.0 - values
    picture = np.empty(pixels.shape + (2,), dtype=np.uint8)
    picture[...] = UNKNOWN
    picture[occupancy > occupied_thresh] = OCCUPIED
    picture[occupancy < free_thresh] = FREE
    return picture


@router.get(
    "/maps/{map_id}/grid.png",
    summary="The map's occupancy grid as a PNG, for display",
    response_class=Response,
    responses={200: {"content": {"image/png": {}}}, 304: {"description": "Not modified (the grid's checksum is the ETag)"}},
)
def get_grid_png(request: Request, map_id: str = MapId, service: Service = Depends(get_service)) -> Response:
    """Place it with `GET /maps/{map}/grid`: its lower-left corner at `origin`, `resolution` metres per pixel."""
    trace = Trace()
    iris = require_map(service.kb, map_id, trace)
    info = read_grid_info(service.kb, iris, trace)
    if info is None:
        raise NotFound(f"map {map_id!r} has no occupancy grid")
    etag = f'"{info.sha256}"'
    headers = {"ETag": etag, "Cache-Control": "no-cache"}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    pgm = read_grid_image(service.kb, iris, trace)
    if pgm is None:  # detached between the two reads
        raise NotFound(f"map {map_id!r} has no occupancy grid")
    pixels, maxval = parse_pgm(pgm)
    m = info.metadata
    picture = grid_picture(pixels, maxval, m.negate, m.occupied_thresh, m.free_thresh)
    return Response(encode_png(picture), media_type="image/png", headers=headers)
