"""Reasoning: OWL 2 RL closure into each map's inferred graph, room categories, consistency checks.

Public names only; see the modules: `tbox` (owlrl's closure of the ontology), `schema` and `engine` (the compiled
A-box rules), `live` (freshness), `model` (room models), `rooms` (the API other layers use), `upstream` (the
original ViMantic ontology).
"""

from reasoning.closure import MapReasoning, reason_map, replace_inferred
from reasoning.consistency import ConsistencyReport, Inconsistency
from reasoning.engine import Materialization
from reasoning.live import LiveReasoning
from reasoning.model import MODELS, THRESHOLD, Model
from reasoning.priors import Priors, load_priors
from reasoning.rooms import CategoryProbability, CategoryReason, CrispReason, ObjectReason, RoomCategories, room_categories
from reasoning.schema import UnsupportedOntology
from reasoning.tbox import TBox, close_tbox, load_tbox

__all__ = [
    "MODELS",
    "THRESHOLD",
    "CategoryProbability",
    "CategoryReason",
    "ConsistencyReport",
    "CrispReason",
    "Inconsistency",
    "LiveReasoning",
    "MapReasoning",
    "Materialization",
    "Model",
    "ObjectReason",
    "Priors",
    "RoomCategories",
    "TBox",
    "UnsupportedOntology",
    "close_tbox",
    "load_priors",
    "load_tbox",
    "reason_map",
    "replace_inferred",
    "room_categories",
]
