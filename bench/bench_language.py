"""Tasks in words: how many hand-written commands are understood as meant, with and without the optional model, and
how long interpreting and answering take (on a simulated house).

The accuracy peer is label matching alone; the latency peer is the same request without the model.
"""

from __future__ import annotations

import statistics
import time

from bench.common import Result
from ingest import LayoutIn, parse_body
from kb import KnowledgeBase
from queries.ask import ask
from queries.functions import load_functions
from queries.language import NotUnderstood, interpret, load_lexicon, model_installed, packaged_encoder, semantic_index
from reasoning import reason_map, replace_inferred
from tests.helpers import ndjson
from tests.queries.language.commands import COMMANDS, MORE, PARAPHRASES, understood_as
from vimantic.service import Service
from vimantic.simulator import generate

TOPIC = "language"


def _accuracy(table, lexicon, functions, index) -> float:  # type: ignore[no-untyped-def]
    right = 0
    for text, expected in table:
        try:
            right += understood_as(interpret(text, lexicon, functions, index), expected)
        except NotUnderstood:
            pass
    return 100.0 * right / len(table)


def _median_ms(action, repeats: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def run(quick: bool) -> list[Result]:
    kb = KnowledgeBase.open(None)
    lexicon, functions = load_lexicon(kb), load_functions(kb)
    kb.close()
    index = None
    results: list[Result] = []
    if model_installed():
        started = time.perf_counter()
        encoder = packaged_encoder()
        assert encoder is not None
        index = semantic_index(encoder, lexicon)
        results.append(Result(TOPIC, "model load + label embeddings (first request)", time.perf_counter() - started, "s", higher_is_better=False,
                              note="once per process; 0 when already loaded"))
    note = None if index is not None else "model not installed (pip install 'vimantic[nlp]')"
    for name, table in (("the 30 commands", COMMANDS), ("15 more commands", MORE), ("15 paraphrases", PARAPHRASES)):
        plain = _accuracy(table, lexicon, functions, None)
        if index is None:
            results.append(Result(TOPIC, f"understood as meant: {name}, labels only", plain, "%", note=note))
        else:
            results.append(Result(TOPIC, f"understood as meant: {name}, with the model", _accuracy(table, lexicon, functions, index), "%",
                                  peer="labels only", peer_value=plain))
    repeats = 3 if quick else 10
    texts = [t for t, _ in COMMANDS]

    def interpret_all(semantic):  # type: ignore[no-untyped-def]
        for text in texts:
            try:
                interpret(text, lexicon, functions, semantic)
            except NotUnderstood:
                pass

    plain_ms = _median_ms(lambda: interpret_all(None), repeats) / len(texts)
    if index is None:
        results.append(Result(TOPIC, "interpret one command, labels only", plain_ms, "ms", higher_is_better=False))
    else:
        results.append(Result(TOPIC, "interpret one command, with the model", _median_ms(lambda: interpret_all(index), repeats) / len(texts), "ms",
                              peer="labels only", peer_value=plain_ms, higher_is_better=False))

    if index is not None:
        hard = [t for t, _ in PARAPHRASES]

        def interpret_hard(semantic):  # type: ignore[no-untyped-def]
            for text in hard:
                try:
                    interpret(text, lexicon, functions, semantic)
                except NotUnderstood:
                    pass

        results.append(Result(TOPIC, "interpret one paraphrase (embeds the sentence), with the model", _median_ms(lambda: interpret_hard(index), repeats) / len(hard),
                              "ms", peer="labels only", peer_value=_median_ms(lambda: interpret_hard(None), repeats) / len(hard), higher_is_better=False))

    simulation = generate(0)
    with Service.open(None) as service:
        map_id = simulation.layout["map"]
        service.ingestion.put_map(map_id, LayoutIn.model_validate(simulation.layout)).result()
        messages, _ = parse_body(ndjson(*simulation.messages))
        service.ingestion.ingest(map_id, messages).result()
        replace_inferred(service.kb, map_id, reason_map(service.kb, map_id).materialization.output()).result()
        robot = simulation.messages[-1]["robot"]

        def ask_all(semantic):  # type: ignore[no-untyped-def]
            for text in texts:
                ask(service.kb, service.objects, map_id, text, robot=robot, room_vocabulary=service.ingestion.room_categories,
                    semantic=semantic, lexicon=lexicon, functions=functions)

        plain_ask = _median_ms(lambda: ask_all(None), max(1, repeats // 3)) / len(texts)
        if index is None:
            results.append(Result(TOPIC, "ask on a simulated house, one command, labels only", plain_ask, "ms", higher_is_better=False))
        else:
            results.append(Result(TOPIC, "ask on a simulated house, one command, with the model", _median_ms(lambda: ask_all(index), max(1, repeats // 3)) / len(texts),
                                  "ms", peer="labels only", peer_value=plain_ask, higher_is_better=False))
    return results
