"""Rule-based reading of instruction and caption wording for the offline model.

What a person would take from the words alone: the named carrier ("on the desk"), the
category words present, the content words left over, and a label without articles and colour
words for matching against Housekeep names.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from openin_bench.vocab import COLOR_NAMES, COLOR_SYNONYMS

ARTICLES = ("the", "a", "an", "my", "some", "that", "this")
STOPWORDS = frozenset(
    ARTICLES
    + (
        "find",
        "go",
        "to",
        "where",
        "is",
        "are",
        "take",
        "me",
        "bring",
        "get",
        "show",
        "look",
        "for",
        "please",
        "i",
        "i'm",
        "im",
        "want",
        "need",
        "would",
        "like",
        "can",
        "you",
        "it",
        "of",
        "and",
        "or",
        "on",
        "in",
        "at",
        "with",
        "something",
        "thing",
        "one",
        "object",
        "item",
    )
)
_ON_CARRIER = re.compile(r"\bon (?:top of )?(?:" + "|".join(ARTICLES) + r") ([a-z][a-z ]*?)\s*(?:[.,;!?]|$)")
_COLOR_OR_ARTICLE = re.compile(r"\b(?:" + "|".join((*ARTICLES, *COLOR_NAMES, *COLOR_SYNONYMS)) + r")\b")


def normalize(text: str) -> str:
    """Lower case, single spaces, curly apostrophes straightened."""
    return " ".join(text.lower().replace("\u2019", "'").split())


def split_carrier(text: str) -> tuple[str | None, str]:
    """("desk", "find the black mug.") from "find the black mug on the desk." (normalised text)."""
    m = _ON_CARRIER.search(text)
    if m is None:
        return None, text
    return m.group(1), (text[: m.start()] + text[m.end(1) :]).strip()


def named_categories(text: str, vocabulary: Sequence[str]) -> tuple[str, ...]:
    """Vocabulary entries written in ``text`` (singular or plural), in order of appearance."""
    found = []
    for category in vocabulary:
        m = re.search(r"\b" + re.escape(category) + r"(?:e?s)?\b", text)
        if m:
            found.append((m.start(), category))
    return tuple(c for _, c in sorted(found))


def content_words(text: str) -> list[str]:
    """Words that may name an object: not stopwords, not colours."""
    words = re.findall(r"[a-z][a-z']*", text)
    return [w for w in words if w not in STOPWORDS and w not in COLOR_NAMES and w not in COLOR_SYNONYMS]


def bare_label(label: str) -> str:
    """ "a black ceramic mug" -> "ceramic mug": what is left for category matching."""
    bare = " ".join(_COLOR_OR_ARTICLE.sub(" ", normalize(label)).split())
    return bare or normalize(label)
