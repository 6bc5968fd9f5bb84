"""Agent registry: names -> factories (built in, or plug-ins of the entry-point group
``openin_bench.agents``), and the baseline configs (``<label>.yaml``: agent + params) of the
shipped ``baselines/`` and the user's directories (``--baselines-dir``, ``$OPENIN_BASELINES_DIR``).

An agent config is a name plus keyword parameters, checked when read against the factory's
typed parameter model (``params_model``); its hash identifies a leaderboard row.
"""

from __future__ import annotations

import difflib
import hashlib
import inspect
import json
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib.metadata import entry_points

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from ..datadirs import search_path
from ..validation import first_error
from .ofm import OFMAgent
from .openin.agent import OpenINAgent
from .reference import OracleAgent, RandomAgent
from .vlfm import VLFMAgent

ENTRY_POINT_GROUP = "openin_bench.agents"

_BUILT_IN: dict[str, tuple[Callable[..., object], str]] = {
    "ofm": (
        OFMAgent,
        "OpenFMNav-like: semantic grid of detections above a threshold, largest target component as goal (caption-majority colour), top-4 frontiers scored by the LLM from the labels around them (empty area neutral)",
    ),
    "openin": (
        OpenINAgent,
        "OpenIN: CRSG from the survey, MDP over carriers and candidates (P_R, LLM carrier choice), target determination, CRSG adaptation",
    ),
    "oracle": (
        OracleAgent,
        "privileged reference: fewest-move path of the action lattice on the ground truth, then stop",
    ),
    "random": (RandomAgent, "reference lower bound: random turns and moves, random stops"),
    "vlfm": (
        VLFMAgent,
        "VLFM-like: value map of a whole-frame co-location prior of the detected labels over the view cone, VLFM's frontier filter and keep rule, category-level detection",
    ),
}


class AgentError(ValueError):
    """An unknown agent or a bad agent config; one line."""


@lru_cache(maxsize=1)
def _factories() -> dict[str, tuple[Callable[..., object], str]]:
    """The built-in agents and every installed plug-in (its summary: ``summary`` or its docstring's first line)."""
    found = dict(_BUILT_IN)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _BUILT_IN:
            raise AgentError(f"plug-in agent {ep.name} ({ep.value}): the name of a built-in agent")
        try:
            factory = ep.load()
        except Exception as e:  # a broken plug-in is one line, not a traceback
            raise AgentError(f"plug-in agent {ep.name} ({ep.value}): cannot load ({type(e).__name__}: {e})") from None
        doc = (inspect.getdoc(factory) or "").strip().splitlines()
        found[ep.name] = (factory, getattr(factory, "summary", None) or (doc[0] if doc else ep.value))
    return found


def registered() -> dict[str, str]:
    """Agent name -> one-line summary."""
    return {name: summary for name, (_, summary) in sorted(_factories().items())}


@lru_cache(maxsize=None)
def params_model(agent: str) -> type[BaseModel]:
    """The typed parameters of a registered agent: its factory's keyword arguments, their
    annotations and defaults; unknown keys are rejected."""
    factory = _factories()[agent][0]
    target = factory.__init__ if inspect.isclass(factory) else factory
    hints = typing.get_type_hints(target)
    fields = {
        name: (hints.get(name, typing.Any), p.default if p.default is not p.empty else ...)
        for name, p in inspect.signature(factory).parameters.items()
        if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }
    config = ConfigDict(extra="forbid", arbitrary_types_allowed=True)
    return create_model(f"{agent}_params", __config__=config, **fields)


def check_params(agent: str, params: dict, where: str) -> dict:
    """``params`` validated against ``agent``'s model (as given, converted where the type says);
    ``AgentError`` naming ``where`` and the field otherwise."""
    try:
        return params_model(agent).model_validate(params).model_dump(exclude_unset=True)
    except ValidationError as e:
        raise AgentError(f"{where}: {first_error(e).replace('field ', 'field params.', 1)}") from None


@dataclass(frozen=True)
class AgentConfig:
    """One leaderboard row: a registered agent with parameters, under a display ``label``."""

    label: str
    agent: str
    params: dict = field(default_factory=dict)

    @property
    def hash(self) -> str:
        blob = json.dumps({"agent": self.agent, "params": self.params}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:12]

    @property
    def privileged(self) -> bool:
        """Whether the agent declares itself privileged (a class attribute of its factory)."""
        return bool(getattr(_factories()[self.agent][0], "privileged", False))

    def build(self):
        factory, _ = _factories()[self.agent]
        try:
            return factory(**self.params)
        except TypeError as e:
            raise AgentError(f"agent {self.label}: bad parameters {self.params} ({e})") from None


def baseline_configs() -> dict[str, AgentConfig]:
    """Every ``<label>.yaml`` (keys: agent, params) of the baseline directories; a label in
    several directories is taken from the first (the user's come before the shipped ones)."""
    configs = {}
    for directory in search_path("baselines"):
        for path in sorted(directory.glob("*.yaml")):
            if path.stem not in configs:
                configs[path.stem] = _read_config(path)
    return configs


def _read_config(path) -> AgentConfig:
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as e:
        raise AgentError(f"{path}: cannot read ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise AgentError(f"{path}: expected a mapping with keys agent, params")
    unknown = sorted(set(data) - {"agent", "params"})
    if unknown:
        raise AgentError(f"{path}: field {unknown[0]}: unknown key (allowed: agent, params)")
    if data.get("agent") not in _factories():
        raise AgentError(f"{path}: field agent: unknown agent {data.get('agent')!r}; see `openin-bench agents`")
    params = data.get("params") or {}
    if not isinstance(params, dict):
        raise AgentError(f"{path}: field params: expected a mapping of parameter names to values")
    return AgentConfig(path.stem, data["agent"], check_params(data["agent"], params, str(path)))


def resolve_agents(spec: str) -> list[AgentConfig]:
    """``all`` or a comma list of baseline labels / registered names -> configs."""
    configs = baseline_configs()
    if spec == "all":
        return list(configs.values())
    out = []
    for name in [s.strip() for s in spec.split(",") if s.strip()]:
        if name in configs:
            out.append(configs[name])
        elif name in _factories():
            out.append(AgentConfig(name, name, {}))
        else:
            close = difflib.get_close_matches(name, sorted(set(configs) | set(_factories())), n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else "; see `openin-bench agents`"
            raise AgentError(f"unknown agent {name!r}{hint}")
    return out
