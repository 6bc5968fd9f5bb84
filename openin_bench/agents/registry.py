"""Agent registry: names -> factories, and the baseline configs in ``baselines/*.yaml``.

An agent config is a name plus keyword parameters; its hash identifies a leaderboard row.
"""

from __future__ import annotations

import difflib
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .ofm import OFMAgent
from .openin.agent import OpenINAgent
from .reference import OracleAgent, RandomAgent
from .vlfm import VLFMAgent

BASELINES_DIR = Path(__file__).resolve().parents[2] / "baselines"

_FACTORIES: dict[str, tuple[Callable[..., object], str]] = {
    "ofm": (OFMAgent, "OpenFMNav-like: semantic grid of detections above a threshold, largest target component as goal (caption-majority colour), top-4 frontiers scored by the LLM from the labels around them (empty area neutral)"),
    "openin": (OpenINAgent, "OpenIN: CRSG from the survey, MDP over carriers and candidates (P_R, LLM carrier choice), target determination, CRSG adaptation"),
    "oracle": (OracleAgent, "privileged reference: fewest-move path of the action lattice on the ground truth, then stop"),
    "random": (RandomAgent, "reference lower bound: random turns and moves, random stops"),
    "vlfm": (VLFMAgent, "VLFM-like: value map of a whole-frame co-location prior of the detected labels over the view cone, VLFM's frontier filter and keep rule, category-level detection"),
}


class AgentError(ValueError):
    """An unknown agent or a bad agent config; one line."""


def register(name: str, factory: Callable[..., object], summary: str) -> None:
    """Add an agent factory (a class or function taking keyword parameters)."""
    _FACTORIES[name] = (factory, summary)


def registered() -> dict[str, str]:
    """Agent name -> one-line summary."""
    return {name: summary for name, (_, summary) in sorted(_FACTORIES.items())}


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
        return bool(getattr(_FACTORIES[self.agent][0], "privileged", False))

    def build(self):
        factory, _ = _FACTORIES[self.agent]
        try:
            return factory(**self.params)
        except TypeError as e:
            raise AgentError(f"agent {self.label}: bad parameters {self.params} ({e})") from None


def baseline_configs() -> dict[str, AgentConfig]:
    """Every ``baselines/<label>.yaml`` (keys: agent, params)."""
    configs = {}
    for path in sorted(BASELINES_DIR.glob("*.yaml")):
        data = yaml.safe_load(path.read_text()) or {}
        unknown = sorted(set(data) - {"agent", "params"})
        if unknown:
            raise AgentError(f"{path}: field {unknown[0]}: unknown key (allowed: agent, params)")
        if data.get("agent") not in _FACTORIES:
            raise AgentError(f"{path}: field agent: unknown agent {data.get('agent')!r}")
        configs[path.stem] = AgentConfig(path.stem, data["agent"], dict(data.get("params") or {}))
    return configs


def resolve_agents(spec: str) -> list[AgentConfig]:
    """``all`` or a comma list of baseline labels / registered names -> configs."""
    configs = baseline_configs()
    if spec == "all":
        return list(configs.values())
    out = []
    for name in [s.strip() for s in spec.split(",") if s.strip()]:
        if name in configs:
            out.append(configs[name])
        elif name in _FACTORIES:
            out.append(AgentConfig(name, name, {}))
        else:
            close = difflib.get_close_matches(name, sorted(set(configs) | set(_FACTORIES)), n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else "; see `openin-bench agents`"
            raise AgentError(f"unknown agent {name!r}{hint}")
    return out
