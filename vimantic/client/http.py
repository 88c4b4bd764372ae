"""`HttpIngest`: the HTTP path for robots that prefer requests to a websocket (`POST /maps/{map}/ingest`).

Each batch is sent as NDJSON with `partial=true`: the valid messages are stored and the others reported. A batch
that fails in transit (connection refused or reset, 502-504) is resent after a backoff; the service recognises
the messages it already stored by (robot, seq), so each one ends up in the store exactly once.

>>> with HttpIngest("http://127.0.0.1:8000", "anto") as http:            # doctest: +SKIP
...     result = http.send_all(messages, batch=500)
...     print(result.accepted, result.duplicates, result.rejected)
1200 0 []
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import httpx

from vimantic.client.backoff import Backoff
from vimantic.client.errors import ClientError, ConnectionLost, Refused
from vimantic.client.protocol import Message, encode_message

RETRY_STATUS = frozenset({502, 503, 504})


@dataclass
class IngestResult:
    """The service's counts for what was sent; `rejected` holds (index in what was sent, error)."""

    accepted: int = 0
    duplicates: int = 0
    rejected: list[tuple[int, str]] = field(default_factory=list)
    detections: int = 0
    fused: int = 0
    objects_created: int = 0
    requests: int = 0
    retries: int = 0

    def add(self, other: IngestResult, offset: int) -> None:
        self.accepted += other.accepted
        self.duplicates += other.duplicates
        self.rejected.extend((offset + index, error) for index, error in other.rejected)
        self.detections += other.detections
        self.fused += other.fused
        self.objects_created += other.objects_created
        self.requests += other.requests
        self.retries += other.retries


class HttpIngest:
    """Batches of v1 messages to one map over HTTP.

    Args:
        server: the service's base URL.
        map_id: the map to feed.
        token: the bearer token, when the service has one.
        give_up_after: seconds of failed attempts at one batch before raising `ConnectionLost`.
    """

    def __init__(
        self,
        server: str,
        map_id: str,
        *,
        token: str | None = None,
        timeout: float = 60.0,
        backoff: Backoff = Backoff(),
        give_up_after: float = 60.0,
    ) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.map_id = map_id
        self._client = httpx.Client(base_url=server.rstrip("/"), headers=headers, timeout=timeout)
        self._backoff = backoff
        self._give_up_after = give_up_after

    def send(self, messages: Iterable[Message]) -> IngestResult:
        """Send one batch (one request); returns once it is stored.

        Raises:
            Refused: the service refused the request (unknown map 404, token 401, body too large 413, ...).
            ConnectionLost: the service could not be reached within `give_up_after`.
        """
        body = "\n".join(encode_message(m) for m in messages).encode()
        result = IngestResult()
        if not body:
            return result
        delays = self._backoff.delays()
        started = time.monotonic()
        while True:
            result.requests += 1
            why = self._post(body, result)
            if why is None:
                return result
            if time.monotonic() - started >= self._give_up_after:
                raise ConnectionLost(f"cannot send to {self._client.base_url} for {self._give_up_after:.0f} s (last: {why})")
            result.retries += 1
            time.sleep(next(delays))

    def send_all(self, messages: Iterable[Message], *, batch: int = 500) -> IngestResult:
        """Send messages in batches of `batch`; `rejected` indexes count from the first message."""
        totals = IngestResult()
        chunk: list[Message] = []
        offset = 0
        for message in messages:
            chunk.append(message)
            if len(chunk) >= batch:
                totals.add(self.send(chunk), offset)
                offset += len(chunk)
                chunk = []
        if chunk:
            totals.add(self.send(chunk), offset)
        return totals

    def _post(self, body: bytes, result: IngestResult) -> str | None:
        """One attempt: fills `result` and returns None, or returns why it should be retried."""
        try:
            response = self._client.post(
                f"/maps/{self.map_id}/ingest", params={"partial": "true"}, content=body, headers={"Content-Type": "application/x-ndjson"}
            )
        except httpx.TransportError as error:
            return str(error) or type(error).__name__
        if response.status_code in RETRY_STATUS:
            return f"HTTP {response.status_code}"
        try:
            data = response.json()
        except ValueError as error:
            raise ClientError(f"the service answered {response.status_code} with a body that is not JSON") from error
        if response.status_code >= 400:
            raise Refused(f"the service answered {response.status_code}: {data.get('error', data)}", response.status_code)
        result.accepted, result.duplicates = data["accepted"], data["duplicates"]
        result.rejected = [(r["index"], r["error"]) for r in data["rejected"]]
        result.detections, result.fused = data.get("detections", 0), data.get("fused", 0)
        result.objects_created = data.get("objects_created", 0)
        return None

    def close(self) -> None:
        self._client.close()

    def __enter__(self) -> HttpIngest:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
