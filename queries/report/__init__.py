"""The report manager: a map's quality against ground truth or another map, with an optional SVG plot."""

from queries.report.errors import FALSE_NEGATIVE_CAUSES, FALSE_POSITIVE_CAUSES, Errors, FalseNegative, FalsePositive, FusedInto, SourceCount
from queries.report.report import (
    DEFAULT_MAX_DISTANCE,
    DEFAULT_MIN_IOU,
    ObjectEntry,
    ReferenceEntry,
    ReferenceObject,
    ReferenceRoom,
    Report,
    RoomEntry,
    Score,
    build_report,
    map_as_reference,
)
from queries.report.svg import report_svg

__all__ = [
    "DEFAULT_MAX_DISTANCE",
    "DEFAULT_MIN_IOU",
    "FALSE_NEGATIVE_CAUSES",
    "FALSE_POSITIVE_CAUSES",
    "Errors",
    "FalseNegative",
    "FalsePositive",
    "FusedInto",
    "ObjectEntry",
    "ReferenceEntry",
    "ReferenceObject",
    "ReferenceRoom",
    "Report",
    "RoomEntry",
    "Score",
    "SourceCount",
    "build_report",
    "map_as_reference",
    "report_svg",
]
