"""Recovery runs inside the write job that first loads a map, and must not wait for that job to finish.

Regression: `remove_orphan_detections` submitted its delete to the single writer and waited for it, from inside
a write job on that writer, so the first write to a map with orphan detections hung for ever. In process and
without a kill (the SIGKILL version is `test_sigkill.py`): orphans are made by writing detections without their
frame, the way a crash after the bulk load leaves them.
"""

from __future__ import annotations

from pathlib import Path

from pyoxigraph import RdfFormat

from ingest import parse_body
from kb import mapping
from kb.iris import MapIris
from kb.ntriples import iri
from kb.records import Box, DetectionRecord
from tests.durability.store_checks import exact_problems, read_map
from tests.helpers import detection, detections_message, layout, ndjson
from vimantic.service import Service

ANSWER_WITHIN = 60.0  # seconds: a hang fails the test instead of stalling the suite


def test_the_first_write_after_a_crash_removes_orphans_and_stores_the_resend_once(tmp_path: Path) -> None:
    iris = MapIris.of("m")
    with Service.open(tmp_path / "store") as service:
        service.ingestion.put_map("m", layout()).result(ANSWER_WITHIN)
        orphan = DetectionRecord(robot="r1", seq=5, index=0, label="bottle", score=0.9, box=Box(2, 1, 0.7, 0, 0.08, 0.08, 0.25),
                                 object_number=1, filtered=None, scores=None)
        lines = mapping.detection_statements(iris, orphan)
        service.kb.store.bulk_load("".join(f"{line[:-1]}{iri(iris.graph)} .\n" for line in lines), format=RdfFormat.N_QUADS)
    with Service.open(tmp_path / "store") as service:
        assert len(read_map(service.kb.store, "m").orphans) == 1
        messages, rejected = parse_body(ndjson(detections_message(5, detection("bottle"))))
        report = service.ingestion.ingest("m", messages, rejected=rejected).result(ANSWER_WITHIN)
        assert (report.accepted, report.duplicates) == (1, 0)
        contents = read_map(service.kb.store, "m")
        assert not exact_problems(contents, "m", {("r1", 5): 1})
