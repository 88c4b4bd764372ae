"""schemathesis against the app's own OpenAPI, over a real server: no 5xx, and answers as documented.

Cases are generated from the app's OpenAPI document (built at collection from the same `create_app` the server
runs, so a new route is fuzzed without touching this file) for every HTTP operation, valid and invalid ones, and
sent to a real uvicorn over an on-disk store. Path parameters name the seeded map and its first object half of the
time (so that cases reach past the 404s), random values otherwise. Checks: no 5xx, and the content type and body of
every documented answer match the schema. In `make test`: the documented examples and two generated
cases per operation (about 100 in all). Under `make fuzz`: thirty per operation and schemathesis' coverage phase
(boundary values of every parameter): ≥ 1,000 in all, checked, and the count printed.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from typing import Any

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from schemathesis.checks import load_all_checks

from tests.conftest import RunningServer, start_server
from tests.fuzz.profiles import fuzzing
from tests.helpers import TWO_ROOMS, detection, detections_message, ndjson
from vimantic.api import create_app
from vimantic.config import Settings
from vimantic.service import Service

load_all_checks()
from schemathesis.checks import CHECKS  # noqa: E402  (registered by load_all_checks)

pytestmark = pytest.mark.fuzz  # quick here, long under `make fuzz` (see tests.fuzz.profiles)

MAP = "fz"
CHECKED = [CHECKS.get_one(name) for name in ("not_a_server_error", "content_type_conformance", "response_schema_conformance")]
FUZZ_CASES = 1000
EXAMPLES_PER_OPERATION = 30 if fuzzing() else 2
"""41 operations today: 110 cases in `make test` (coverage phase off), over 3,000 under `make fuzz`."""
CASES: Counter[str] = Counter()


def _seed(server: RunningServer) -> None:
    with server.client() as http:
        http.put(f"/maps/{MAP}", json=TWO_ROOMS).raise_for_status()
        body = ndjson(*(detections_message(seq, detection("bottle", 1.0, 0.0), detection("chair", 0.5, 0.3)) for seq in range(1, 5)))
        http.post(f"/maps/{MAP}/ingest", content=body, headers={"Content-Type": "application/x-ndjson"}).raise_for_status()


def _openapi() -> dict[str, Any]:
    # schemathesis' lazy pytest loader (from_fixture) does not run under pytest 9, so the document is read from
    # the app itself at collection; the cases still go over the network to a real server (`seeded` below).
    with Service.open(None) as service:
        return create_app(service, Settings()).openapi()


def _wire_text(ctx: Any, value: Any) -> bytes:
    """A body for the RDF and NDJSON media types: text as it is, anything else as JSON (one line per item)."""
    if isinstance(value, bytes):
        return value
    if isinstance(value, str):
        return value.encode("utf-8", errors="surrogatepass")
    if isinstance(value, list):
        return "\n".join(json.dumps(item) for item in value).encode()
    return json.dumps(value).encode()


DOCUMENT = _openapi()
BUILT_IN = {"application/json", "application/x-www-form-urlencoded", "multipart/form-data", "text/plain", "application/octet-stream"}
OTHER_MEDIA_TYPES = sorted(
    {media for path in DOCUMENT["paths"].values() for op in path.values() for media in op.get("requestBody", {}).get("content", {})} - BUILT_IN
)
if OTHER_MEDIA_TYPES:
    schemathesis.serializer(*OTHER_MEDIA_TYPES)(_wire_text)
schema = schemathesis.openapi.from_dict(DOCUMENT)
# schemathesis' coverage phase adds dozens of boundary cases per operation whatever max_examples says: only in
# the long run.
schema.config.phases.coverage.enabled = fuzzing()


@schema.hook
def flatmap_path_parameters(context: Any, path_parameters: dict[str, Any]) -> st.SearchStrategy[dict[str, Any]]:
    if not path_parameters:
        return st.just(path_parameters)
    known = {**path_parameters}
    if "map_id" in known:
        known["map_id"] = MAP
    if "object_id" in known:
        known["object_id"] = 1
    return st.sampled_from([path_parameters, known])


@pytest.fixture(scope="module")
def fuzzed_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RunningServer]:
    """One real server for every operation (a server per operation would cost more than the cases)."""
    settings = Settings()
    with Service.open(tmp_path_factory.mktemp("openapi") / "store") as service:
        uv, thread, url = start_server(service, settings)
        yield RunningServer(url=url, service=service, settings=settings)
        uv.should_exit = True
        thread.join(10)


@pytest.fixture
def seeded(fuzzed_server: RunningServer) -> RunningServer:
    """The server with map `fz` and its objects (again: an earlier operation may have deleted them)."""
    _seed(fuzzed_server)
    return fuzzed_server


@pytest.fixture(scope="module", autouse=True)
def _count_cases(request: pytest.FixtureRequest) -> Iterator[None]:
    yield
    total = sum(CASES.values())
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(f"schemathesis: {total} cases over {len(CASES)} operations")
    if fuzzing():
        assert total >= FUZZ_CASES, f"only {total} cases ran: {dict(CASES)}"


@schema.parametrize()
@settings(max_examples=EXAMPLES_PER_OPERATION, suppress_health_check=[HealthCheck.function_scoped_fixture])  # one server, many cases
def test_every_operation_answers_without_5xx_and_as_documented(case: Any, seeded: RunningServer) -> None:
    CASES[case.operation.label] += 1
    case.call_and_validate(base_url=seeded.url, checks=CHECKED)
