"""Navigation: path lengths over a map's rooms and doors, or over its occupancy grid when it has one."""

from queries.navigation.grid_store import GridInfo, delete_grid, put_grid, read_grid_info
from queries.navigation.gridsearch import PassableGrid
from queries.navigation.navigator import Navigator, read_layout
from queries.navigation.occupancy import MapMetadata, OccupancyGrid, dilate, parse_map_yaml, parse_pgm
from queries.navigation.rooms import RoomGraph, Route

__all__ = [
    "GridInfo",
    "MapMetadata",
    "Navigator",
    "OccupancyGrid",
    "PassableGrid",
    "RoomGraph",
    "Route",
    "delete_grid",
    "dilate",
    "parse_map_yaml",
    "parse_pgm",
    "put_grid",
    "read_grid_info",
    "read_layout",
]
