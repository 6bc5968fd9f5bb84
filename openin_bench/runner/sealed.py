"""Sealed agents: each agent in a process of its own that sees only what crosses a pipe.

``run suite --sealed`` hands the worker a ``SealedAgent`` instead of the agent: the agent is
built in a child process, which receives the ``EpisodeStart``, the survey and each observation
(pickled copies) and returns actions. It can reach nothing of the worker: not the env, the
scene, the renderer or the episode, so an agent that reads them through Python fails there.
Records are identical to the normal mode's (the agent gets the same seeds and inputs).

A sealed process can still read shipped files (the committed scenes and episodes). The
practice that closes that door is a held-out test split: a leaderboard host generates its
test homes from seeds it does not publish (suites can name homes by seed), so no shipped file
describes them. Privileged reference agents (the oracle) need the live ground truth and run
unsealed; the record says which agents were.

One child per (worker, agent config) serves every job of that agent; the agent itself is
rebuilt for every job, as in the normal mode.
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback

from ..agents.registry import AgentConfig

_ctx = mp.get_context("spawn")


class SealedAgentError(RuntimeError):
    """The sealed agent raised; the message carries its traceback."""


def _serve(config: AgentConfig, conn) -> None:
    """The child: build the agent per job, answer reset / prepare / act until told to stop."""
    from .orphans import exit_with_parent
    from .worker import limit_threads

    exit_with_parent()
    limit_threads()
    agent = None
    while True:
        try:
            message = conn.recv()
        except EOFError:  # the worker went without a word (it was stopped)
            return
        if message is None:
            return
        verb, payload = message
        try:
            if verb == "build":
                agent = config.build()
                reply = (
                    agent.name,
                    bool(agent.privileged),
                    bool(getattr(agent, "uses_survey", False)),
                    callable(getattr(agent, "state_picture", None)),
                )
            elif verb == "reset":
                reply = agent.reset(payload)
            elif verb == "prepare":
                reply = agent.prepare(payload)
            elif verb == "picture":
                reply = agent.state_picture(payload)
            else:
                t0 = time.perf_counter()
                action = int(agent.act(payload))
                reply = (action, time.perf_counter() - t0)
            conn.send(("ok", reply))
        except Exception:
            conn.send(("error", traceback.format_exc()))


class SealedProcess:
    """The child process of one agent config and the pipe to it."""

    def __init__(self, config: AgentConfig):
        self.config = config
        self._conn, child = _ctx.Pipe()
        self._proc = _ctx.Process(target=_serve, args=(config, child), daemon=True)
        self._proc.start()
        child.close()

    def call(self, verb: str, payload=None):
        self._conn.send((verb, payload))
        status, reply = self._conn.recv()
        if status != "ok":
            raise SealedAgentError(f"sealed agent {self.config.label} failed in {verb}:\n{reply}")
        return reply

    def close(self) -> None:
        if self._proc.is_alive():
            self._conn.send(None)
            self._proc.join(timeout=10)
        if self._proc.is_alive():
            self._proc.terminate()


class SealedAgent:
    """Stands in for the agent in the worker; forwards the Agent protocol over the pipe.

    ``ipc_s`` accumulates the time per step spent outside the agent's own ``act`` (pickling,
    the pipe, the process switch): the cost of sealing.
    """

    def __init__(self, process: SealedProcess):
        self._process = process
        self.name, self.privileged, self.uses_survey, self.offers_picture = process.call("build")
        self.steps = 0
        self.ipc_s = 0.0

    def reset(self, start) -> None:
        self._process.call("reset", start)

    def prepare(self, survey) -> None:
        self._process.call("prepare", survey)

    def state_picture(self, observation: dict):
        """The sealed agent's picture of its state (None when it offers none)."""
        return self._process.call("picture", observation) if self.offers_picture else None

    def act(self, observation: dict) -> int:
        t0 = time.perf_counter()
        action, inside = self._process.call("act", observation)
        self.ipc_s += time.perf_counter() - t0 - inside
        self.steps += 1
        return action
