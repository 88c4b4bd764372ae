"""The default fusion: label distributions, association under position noise, existence from evidence.

One concept per module: `labels` (the confusion model and each object's class belief), `association` (geometry and
labels of a detection against an object), `extent` (robust boxes), `existence` (log-odds from hits and misses),
`visibility` and `walls` (what a camera should have seen), `track` (one object's evidence and how it is stored),
`manager` (the object manager that puts them together), `context` (what all maps share).
"""

from ingest.fusion.context import FusionContext
from ingest.fusion.labels import ConfusionModel, LabelBelief
from ingest.fusion.manager import FusionObjectManager
from ingest.fusion.parameters import DEFAULT_PARAMETERS, FusionParameters
from ingest.fusion.visibility import CameraView
from ingest.fusion.walls import Walls

__all__ = [
    "DEFAULT_PARAMETERS",
    "CameraView",
    "ConfusionModel",
    "FusionContext",
    "FusionObjectManager",
    "FusionParameters",
    "LabelBelief",
    "Walls",
]
