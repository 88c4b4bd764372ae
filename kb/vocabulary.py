"""Namespaces and the terms of the vimantic ontology that code refers to by name.

The ontology itself lives in `ontologies/vimantic.ttl`; this module only names the IRIs that Python builds
triples with, so that a typo is an import error rather than a silent wrong predicate.
"""

from __future__ import annotations

from typing import Final

VM: Final = "https://w3id.org/vimantic/ontology#"
RDF: Final = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
RDFS: Final = "http://www.w3.org/2000/01/rdf-schema#"
OWL: Final = "http://www.w3.org/2002/07/owl#"
XSD: Final = "http://www.w3.org/2001/XMLSchema#"
SKOS: Final = "http://www.w3.org/2004/02/skos/core#"
SOSA: Final = "http://www.w3.org/ns/sosa/"
PROV: Final = "http://www.w3.org/ns/prov#"
GEO: Final = "http://www.opengis.net/ont/geosparql#"
BOT: Final = "https://w3id.org/bot#"

ONTOLOGY_IRI: Final = "https://w3id.org/vimantic/ontology"
SUBCLASSES_IRI: Final = ONTOLOGY_IRI + "/subclasses"
"""The graph of every `c rdfs:subClassOf d` the T-box entails between named classes (reflexive, transitive), so that
queries ask one triple pattern instead of the path `rdfs:subClassOf*`, which Oxigraph plans badly when the class is a
bound value (hundreds of milliseconds instead of one)."""
"""The T-box's ontology IRI, which is also the named graph it is loaded into."""

MAP_BASE: Final = "https://w3id.org/vimantic/map/"
"""Map graphs are `MAP_BASE + map_id`; their inferences go to `MAP_BASE + map_id + "/inferred"`."""

PREFIXES: Final = {
    "vm": VM,
    "rdf": RDF,
    "rdfs": RDFS,
    "owl": OWL,
    "xsd": XSD,
    "skos": SKOS,
    "sosa": SOSA,
    "prov": PROV,
    "geo": GEO,
    "bot": BOT,
}

# Classes
HOUSE: Final = VM + "House"
ROOM: Final = VM + "Room"
DOOR: Final = VM + "Door"
ROBOT: Final = VM + "Robot"
FRAME: Final = VM + "Frame"
DETECTION: Final = VM + "Detection"
OBJECT: Final = VM + "Object"
MAP_SETTINGS: Final = VM + "MapSettings"

# Properties
TYPE: Final = RDF + "type"
LABEL: Final = RDFS + "label"
SUBCLASS_OF: Final = RDFS + "subClassOf"
ALT_LABEL: Final = SKOS + "altLabel"
AS_WKT: Final = GEO + "asWKT"
WAS_ATTRIBUTED_TO: Final = PROV + "wasAttributedTo"
RESULT_TIME: Final = SOSA + "resultTime"
HAS_ROOM: Final = VM + "hasRoom"
SETTINGS: Final = VM + "settings"
CONNECTS: Final = VM + "connects"
IS_PART_OF: Final = VM + "isPartOf"
LOCATED_IN: Final = VM + "locatedIn"
IN_FRAME: Final = VM + "inFrame"
X: Final = VM + "x"
Y: Final = VM + "y"
Z: Final = VM + "z"
YAW: Final = VM + "yaw"
SIZE_X: Final = VM + "sizeX"
SIZE_Y: Final = VM + "sizeY"
SIZE_Z: Final = VM + "sizeZ"
SCORE: Final = VM + "score"
N_DETECTIONS: Final = VM + "nDetections"
FIRST_SEEN: Final = VM + "firstSeen"
LAST_SEEN: Final = VM + "lastSeen"
DETECTED_LABEL: Final = VM + "detectedLabel"
BOX: Final = VM + "box"
SCORES: Final = VM + "scores"
FILTERED_OUT: Final = VM + "filteredOut"
SEQ: Final = VM + "seq"
POSE: Final = VM + "pose"
MIN_SCORE: Final = VM + "minScore"
MAX_DISTANCE: Final = VM + "maxDistance"
MERGE_DISTANCE: Final = VM + "mergeDistance"
GAMMA: Final = VM + "gamma"
NEXT_OBJECT: Final = VM + "nextObject"
# Fusion beyond the paper (issue 11): map settings, object evidence, frames' cameras and replay order.
FUSION_MODE: Final = VM + "fusionMode"
EXISTENCE_THRESHOLD: Final = VM + "existenceThreshold"
FUSION_MIN_SCORE: Final = VM + "fusionMinScore"
FUSION_MAX_DISTANCE: Final = VM + "fusionMaxDistance"
NEGATIVE_EVIDENCE: Final = VM + "negativeEvidence"
CAMERA: Final = VM + "camera"
SHOWN: Final = VM + "shown"
EXISTENCE: Final = VM + "existence"
CATEGORY_DISTRIBUTION: Final = VM + "categoryDistribution"
FUSION_STATE: Final = VM + "fusionState"
ARRIVAL: Final = VM + "arrival"
NEXT_ARRIVAL: Final = VM + "nextArrival"
OBJECTS_BEHIND: Final = VM + "objectsBehind"

# Datatypes
XSD_DOUBLE: Final = XSD + "double"
XSD_INTEGER: Final = XSD + "integer"
XSD_STRING: Final = XSD + "string"
XSD_DATETIME: Final = XSD + "dateTime"
XSD_BOOLEAN: Final = XSD + "boolean"
WKT_LITERAL: Final = GEO + "wktLiteral"
