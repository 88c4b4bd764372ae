"""Task queries: one `.rq` file per question beside the Python that runs it. Reads through kb."""

from queries.choose_robot import RobotChoice, choose_robot
from queries.explain import QueryRun, Trace
from queries.find_object import Candidate, FindResult, Place, find_object
from queries.objects import ObjectView, list_objects, map_summary
from queries.review import ReviewResult, review

__all__ = [
    "Candidate",
    "FindResult",
    "ObjectView",
    "Place",
    "QueryRun",
    "ReviewResult",
    "RobotChoice",
    "Trace",
    "choose_robot",
    "find_object",
    "list_objects",
    "map_summary",
    "review",
]
