"""Language models agents ask typed commonsense and vision questions (DESIGN.md section 7).

Owns the ``LanguageModel`` protocol and its backends: ``offline`` (default; Housekeep votes +
SBERT + pixel colour, a stand-in for GPT-4o), ``openai`` (any OpenAI-compatible endpoint,
replies cached in SQLite) and ``replay`` (that cache only). Build one with
``make_language_model``.
"""

from openin_bench.llm.factory import LLMConfigError, make_language_model, parse_config
from openin_bench.llm.protocol import (
    CacheMissError,
    LanguageModel,
    LLMError,
    LLMReplyError,
    LLMRequestError,
    ParsedInstruction,
)

__all__ = [
    "CacheMissError",
    "LLMConfigError",
    "LLMError",
    "LLMReplyError",
    "LLMRequestError",
    "LanguageModel",
    "ParsedInstruction",
    "make_language_model",
    "parse_config",
]
