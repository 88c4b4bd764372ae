"""Where a CLI command runs: on the embedded store (`--data DIR`) or against a running service (`--server URL`).

Both backends answer with the same JSON shapes as the HTTP API, so every command prints the same either way.
"""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path
from typing import Any, Protocol

import httpx
from httpx import Response
from pyoxigraph import NamedNode, QueryBoolean, QuerySolutions

from ingest import LayoutIn, parse_body
from kb.errors import InvalidInput, StoreUnavailable, VimanticError
from kb.iris import MapIris
from kb.vocabulary import ONTOLOGY_IRI
from queries import list_objects
from vimantic.api.models import IngestOut, ObjectOut, ObjectsOut, RejectedOut
from vimantic.api.sparql_results import ask_json, select_json
from vimantic.config import default_data_dir
from reasoning import LiveReasoning
from vimantic.service import Service


class CommandError(Exception):
    """A failure the CLI reports in one line, with its exit code (2: usage or input, 1: negative result)."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(message)
        self.code = code


class Backend(Protocol):
    def map_exists(self, map_id: str) -> bool: ...
    def put_map(self, map_id: str, layout: dict[str, Any]) -> dict[str, Any]: ...
    def ingest(self, map_id: str, ndjson: bytes) -> dict[str, Any]: ...
    def objects(self, map_id: str, **filters: Any) -> dict[str, Any]: ...
    def find_object(self, map_id: str, body: dict[str, Any]) -> dict[str, Any]: ...
    def sparql(self, query: str, default_graphs: list[str]) -> dict[str, Any]: ...
    def request(self, method: str, path: str, *, json: Any = None, params: dict[str, Any] | None = None, allow: set[int] | None = None) -> Response: ...
    def close(self) -> None: ...


class LocalBackend:
    """Runs commands on the store in `data_dir`, opened for the duration of the command."""

    def __init__(self, data_dir: Path) -> None:
        try:
            self.service = Service.open(data_dir)
        except StoreUnavailable as error:
            raise CommandError(str(error)) from error
        # Room categories and entailments follow the command's writes as they follow a server's (the T-box is closed
        # only when a write asks for it); `close` waits for them.
        self.service.reasoning = LiveReasoning(self.service.kb, self.service.ingestion)
        self._app: Any = None

    def map_exists(self, map_id: str) -> bool:
        return map_id in self.service.maps()

    def put_map(self, map_id: str, layout: dict[str, Any]) -> dict[str, Any]:
        result = self._run(lambda: self.service.ingestion.put_map(map_id, LayoutIn.model_validate(layout)).result())
        return {"map": map_id, "created": result.created, "rooms": result.rooms, "doors": result.doors}

    def ingest(self, map_id: str, ndjson: bytes) -> dict[str, Any]:
        def run() -> dict[str, Any]:
            messages, rejected = parse_body(ndjson)
            report = self.service.ingestion.ingest(map_id, messages, rejected=rejected, partial=True).result()
            return IngestOut(
                accepted=report.accepted,
                duplicates=report.duplicates,
                rejected=[RejectedOut(index=r.index, error=r.error) for r in report.rejected],
                detections=report.detections,
                fused=report.fused,
                filtered=report.filtered,
                objects_created=report.objects_created,
            ).model_dump()

        return self._run(run)

    def objects(self, map_id: str, **filters: Any) -> dict[str, Any]:
        views = self._run(lambda: list_objects(self.service.kb, self.service.objects, map_id, **filters))
        return ObjectsOut(map=map_id, count=len(views), objects=[ObjectOut.of(v) for v in views]).model_dump()

    def find_object(self, map_id: str, body: dict[str, Any]) -> dict[str, Any]:
        return self.request("POST", f"/maps/{map_id}/tasks/find-object", json=body).json()  # type: ignore[no-any-return]

    def request(self, method: str, path: str, *, json: Any = None, params: dict[str, Any] | None = None, allow: set[int] | None = None) -> Response:
        """Any route of the HTTP app (task plugins' routes included), run in-process on the embedded store."""
        if self._app is None:
            from vimantic.api.app import create_app
            from vimantic.config import Settings

            self._app = create_app(self.service, Settings())

        async def call() -> Response:
            # The app over httpx's ASGI transport: no network, no lifespan tasks; errors come back as answers.
            transport = httpx.ASGITransport(app=self._app, raise_app_exceptions=False)
            async with httpx.AsyncClient(transport=transport, base_url="http://embedded") as client:
                return await client.request(method, path, json=json, params=params)

        return _checked(asyncio.run(call()), "the embedded store", allow)

    def sparql(self, query: str, default_graphs: list[str]) -> dict[str, Any]:
        def run() -> dict[str, Any]:
            result = self.service.kb.query(query, default_graph=[NamedNode(g) for g in default_graphs] or None)
            if isinstance(result, QuerySolutions):
                return json.loads(select_json(result, row_limit=1_000_000, deadline=time.monotonic() + 3600))
            if isinstance(result, QueryBoolean):
                return json.loads(ask_json(bool(result)))
            raise InvalidInput("`vimantic query` runs SELECT and ASK queries; use /sparql for CONSTRUCT and DESCRIBE")

        return self._run(run)

    def close(self) -> None:
        if self.service.reasoning is not None:
            self.service.reasoning.settled().result()
        self.service.close()

    @staticmethod
    def _run(action):  # type: ignore[no-untyped-def]
        try:
            return action()
        except VimanticError as error:
            raise CommandError(str(error)) from error
        except ValueError as error:  # pydantic's ValidationError is a ValueError
            raise CommandError(str(error)) from error


class RemoteBackend:
    """Runs commands against a vimantic service at `url` over HTTP."""

    def __init__(self, url: str, token: str | None = None, timeout: float = 60.0) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.url = url.rstrip("/")
        self.client = httpx.Client(base_url=self.url, headers=headers, timeout=timeout)

    def map_exists(self, map_id: str) -> bool:
        response = self._send("GET", f"/maps/{map_id}", allow={404})
        return response.status_code == 200

    def put_map(self, map_id: str, layout: dict[str, Any]) -> dict[str, Any]:
        return self._send("PUT", f"/maps/{map_id}", json=layout).json()  # type: ignore[no-any-return]

    def ingest(self, map_id: str, ndjson: bytes) -> dict[str, Any]:
        response = self._send(
            "POST", f"/maps/{map_id}/ingest", params={"partial": "true"}, content=ndjson, headers={"Content-Type": "application/x-ndjson"}
        )
        return response.json()  # type: ignore[no-any-return]

    def objects(self, map_id: str, **filters: Any) -> dict[str, Any]:
        params = {k: v for k, v in filters.items() if v is not None}
        return self._send("GET", f"/maps/{map_id}/objects", params=params).json()  # type: ignore[no-any-return]

    def find_object(self, map_id: str, body: dict[str, Any]) -> dict[str, Any]:
        return self._send("POST", f"/maps/{map_id}/tasks/find-object", json=body).json()  # type: ignore[no-any-return]

    def sparql(self, query: str, default_graphs: list[str]) -> dict[str, Any]:
        params = [("default-graph-uri", g) for g in default_graphs]
        response = self._send("POST", "/sparql", params=params, content=query.encode(), headers={"Content-Type": "application/sparql-query"})
        return response.json()  # type: ignore[no-any-return]

    def request(self, method: str, path: str, *, json: Any = None, params: dict[str, Any] | None = None, allow: set[int] | None = None) -> Response:
        """Any route of the service."""
        return self._send(method, path, allow=allow, json=json, params=params)

    def close(self) -> None:
        self.client.close()

    def _send(self, method: str, path: str, allow: set[int] | None = None, **options: Any) -> httpx.Response:
        try:
            response = self.client.request(method, path, **options)
        except httpx.TransportError as error:
            raise CommandError(f"cannot reach the vimantic service at {self.url}: {error}") from error
        return _checked(response, self.url, allow)


def _checked(response: Response, where: str, allow: set[int] | None) -> Response:
    """The response, or CommandError with the service's error message (statuses in `allow` pass)."""
    if response.status_code >= 400 and response.status_code not in (allow or set()):
        try:
            message = response.json().get("error") or response.text
        except ValueError:
            message = response.text
        raise CommandError(f"{where} answered {response.status_code}: {message}")
    return response


def open_backend(data: Path | None, server: str | None, token: str | None = None) -> Backend:
    """The backend the options name: --server wins; otherwise the embedded store in --data (or the default)."""
    if server is not None:
        return RemoteBackend(server, token)
    return LocalBackend(data or default_data_dir())


def map_graphs(map_id: str) -> list[str]:
    """The graphs a CLI query sees by default: the map, its inferences and the T-box."""
    iris = MapIris.of(map_id)
    return [iris.graph, iris.inferred, ONTOLOGY_IRI]
