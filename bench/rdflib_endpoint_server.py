"""`python -m bench.rdflib_endpoint_server DATA.nq PORT`: the peer SPARQL endpoint, rdflib-endpoint over uvicorn.

Loads an N-Quads file into an rdflib Dataset and serves it at `http://127.0.0.1:PORT/sparql` in this process,
so that the benchmark measures it over HTTP exactly as it measures vimantic's endpoint.
"""

from __future__ import annotations

import sys

import uvicorn
from rdflib import Dataset
from rdflib_endpoint import SparqlEndpoint


def main() -> None:
    data, port = sys.argv[1], int(sys.argv[2])
    dataset = Dataset()
    dataset.parse(data, format="nquads")
    app = SparqlEndpoint(graph=dataset, path="/sparql", cors_enabled=False)
    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning")


if __name__ == "__main__":
    main()
