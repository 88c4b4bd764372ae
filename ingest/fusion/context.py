"""What the default fusion needs beyond one map: the confusion model, the label resolver and the model's constants.

Built once per knowledge base (the T-box holds the confusions and the class labels) and shared by every map.
"""

from __future__ import annotations

from dataclasses import dataclass

from ingest.fusion.labels import ConfusionModel, confusion_model_from_rows
from ingest.fusion.parameters import DEFAULT_PARAMETERS, FusionParameters
from kb.ontology import Vocabulary
from kb.store import KnowledgeBase


@dataclass(frozen=True)
class FusionContext:
    confusions: ConfusionModel
    objects: Vocabulary
    params: FusionParameters = DEFAULT_PARAMETERS

    @classmethod
    def load(cls, kb: KnowledgeBase, objects: Vocabulary, params: FusionParameters = DEFAULT_PARAMETERS) -> FusionContext:
        """The context of `kb`: its T-box's confusion model over the object classes of `objects`."""
        classes = set(objects.by_label.values())
        rows = kb.select_named("ingest", "confusions")
        return cls(confusion_model_from_rows(classes, rows, params.confusion_floor), objects, params)
