"""The SPARQL query page (vendored YASGUI) in a real headless Chromium: it runs a query against this service's
/sparql and shows the rows, and offers the packaged example queries."""

from __future__ import annotations

from typing import Any

from tests.conftest import RunningServer
from tests.helpers import TWO_ROOMS, detection, detections_message

QUERY = "PREFIX vm: <https://w3id.org/vimantic/ontology#> SELECT ?o ?n WHERE { ?o a vm:Bottle ; vm:nDetections ?n }"


def test_the_query_page_runs_a_query_and_offers_the_examples(server: RunningServer, page: Any) -> None:
    with server.client() as c:
        assert c.put("/maps/anto", json=TWO_ROOMS).status_code == 201
        assert c.post("/maps/anto/ingest", json=[detections_message(s, detection()) for s in (1, 2)]).status_code == 200
    page.goto(f"{server.url}/sparql")
    page.wait_for_selector(".yasqe")
    page.evaluate("(query) => { const tab = window.vimanticYasgui.getTab(); tab.setQuery(query); return tab.query(); }", QUERY)
    page.wait_for_selector(".yasr table")
    table = page.inner_text(".yasr table")
    assert "https://w3id.org/vimantic/map/anto/object/1" in table and '"2"' in table
    titles = page.eval_on_selector_all("#examples option", "options => options.map(o => o.textContent)")
    assert any(t.startswith("The fused objects of one map") for t in titles)
    page.select_option("#examples", label=next(t for t in titles if t.startswith("Counts that summarise one map")))
    assert page.evaluate("window.vimanticYasgui.getTab().getName()") == "map_summary"
    assert "COUNT(?room)" in page.evaluate("window.vimanticYasgui.getTab().getQuery()")
