"""The ask task: `POST /maps/{map}/tasks/ask`, a task in words (a plugin; see `vimantic.plugins`)."""

from __future__ import annotations

import logging

from fastapi import APIRouter, Depends
from fastapi.responses import JSONResponse

from queries.ask import ask
from queries.language import INSTALL_HINT, MODEL_NAME, NotUnderstood, SemanticIndex, load_lexicon, model_installed, packaged_encoder, semantic_index
from queries.language.lexicon import Lexicon
from vimantic.api.ask_models import AskIn, AskOut
from vimantic.api.deps import get_service
from vimantic.api.errors import error_response
from vimantic.api.maps import MapId
from vimantic.plugins import Plugin
from vimantic.service import Service

log = logging.getLogger(__name__)

router = APIRouter(tags=["tasks"])

PLUGIN = Plugin(
    name="ask",
    summary="A task in words ('bring me something to drink from'): its interpretation, a plan and the candidates",
    routers=("vimantic.api.ask:router",),
    commands=(("ask", "vimantic.cli.ask:ask"),),
    queries=("queries/class_texts", "queries/function_texts", "queries/affordances", "queries/class_parents", "queries/room_categories"),
)


def semantic_for(lexicon: Lexicon, wanted: bool) -> tuple[SemanticIndex | None, str | None]:
    """The semantic index when asked for and installed, with the note an answer carries about it."""
    if not wanted:
        return None, "semantic similarity was not asked for ('semantic': false): words were matched by labels, alt labels and comments only."
    if not model_installed():
        return None, f"semantic similarity is off: the optional model is not installed ({INSTALL_HINT}); words were matched by labels, alt labels and comments only."
    try:
        encoder = packaged_encoder()
        assert encoder is not None
        return semantic_index(encoder, lexicon), None
    except (ImportError, OSError, RuntimeError, ValueError):  # a broken optional install must not take the task down
        log.exception("the sentence-embedding model %s could not be loaded", MODEL_NAME)
        return None, (
            "semantic similarity is off: the optional model is installed but could not be loaded (see the service log); "
            "words were matched by labels, alt labels and comments only."
        )


def run_ask(service: Service, map_id: str, body: AskIn) -> AskOut:
    """Raises NotUnderstood (422 with the nearest labels), InvalidInput, NotFound."""
    start = None if body.from_ is None else (body.from_.x, body.from_.y)
    lexicon = load_lexicon(service.kb)
    semantic, note = semantic_for(lexicon, body.semantic)
    result = ask(
        service.kb,
        service.objects,
        map_id,
        body.text,
        robot=body.robot,
        start=start,
        limit=body.limit,
        min_score=body.min_score,
        min_detections=body.min_detections,
        miss_penalty=body.miss_penalty,
        independence=body.independence,
        robot_radius=body.robot_radius,
        room_vocabulary=service.ingestion.room_categories,
        audit=body.explain,
        semantic=semantic,
        lexicon=lexicon,
    )
    return AskOut.of(result, note, explain=body.explain)


@router.post(
    "/maps/{map_id}/tasks/ask",
    response_model=AskOut,
    summary="A task in words: interpretation, plan and candidates",
    responses={
        404: {"description": "No such map or robot"},
        422: {"description": "Not understood (with `not_understood` words and the `nearest` labels), or a malformed request"},
    },
)
def ask_task(body: AskIn, map_id: str = MapId, service: Service = Depends(get_service)) -> AskOut | JSONResponse:
    """Maps the words to the T-box's object classes, functions and room categories through their labels, alt labels
    and comments (exact and lemma matches first; then, when `vimantic[nlp]` is installed, semantic similarity from a
    small sentence-embedding model loaded offline from its package), then looks for the targets as `find-object` and
    `find-for` do. `semantic` says whether the model was used; `note` says why not.
    """
    try:
        return run_ask(service, map_id, body)
    except NotUnderstood as error:
        return error_response(422, str(error), not_understood=error.unmatched, nearest=error.nearest, semantic=error.semantic)
