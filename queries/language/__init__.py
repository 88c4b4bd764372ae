"""Requests in words: tokens and stems, the lexicon of the T-box's terms, optional semantic similarity, interpretation."""

from queries.language.interpret import Interpretation, Match, NotUnderstood, interpret
from queries.language.lexicon import Lexicon, Term, load_lexicon
from queries.language.semantic import INSTALL_HINT, MODEL_NAME, SemanticIndex, model_installed, packaged_encoder, semantic_index
from queries.language.words import content_words, stem, tokens

__all__ = [
    "INSTALL_HINT",
    "MODEL_NAME",
    "Interpretation",
    "Lexicon",
    "Match",
    "NotUnderstood",
    "SemanticIndex",
    "Term",
    "content_words",
    "interpret",
    "load_lexicon",
    "model_installed",
    "packaged_encoder",
    "semantic_index",
    "stem",
    "tokens",
]
