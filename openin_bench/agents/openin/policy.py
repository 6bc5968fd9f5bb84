"""The paper's fixed-policy MDP for a displaced object, named as in the paper.

State S_t = (L_t, CR_t, CT_t, F_t) (Eq. state_variable): the robot's pose, the unexplored
carriers, the candidate targets on unexplored carriers, and the found flag. Actions
A = {Stop, Explore(cr), Goto(ct)} (Eq. action space). Policy pi (Eq. action_policy):

1. F_t = 1 or CR_t empty: Stop;
2. CT_t not empty: Goto the candidate with the largest priority rating P_R (Eq.
   candidate_priority, f(d~) of Eq. f(d));
3. otherwise Explore the carrier the language model picks from CR_t.

Transitions (Eqs. CR_ex_t+1_ .. goto_CT_t+1_): with CR_observed (carriers seen within r that
carry no candidate) and CT_new (new candidates above sigma_1 on unexplored carriers),
CT_t* = CT_t minus the candidates carried by CR_observed, and

- Explore(cr): CR_{t+1} = CR_t \\ ({cr} u CR_observed), CT_{t+1} = CT_t* u CT_new;
- Goto(ct), ct in C(cr_1): CR_{t+1} = CR_t \\ ({cr_1} u CR_observed), CT_{t+1} = (CT_t* u CT_new) \\ {ct}.

CT_t holds candidates on unexplored carriers only (its definition in the state space), so the
candidates of the carrier an action has just explored (cr, or cr_1) leave CT with it: target
determination has compared every object that carrier carries.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, replace


@dataclass(frozen=True)
class PriorityParams:
    """P_R's parameters, the paper's values ("set as omega_1 = 5, omega_2 = 1, d~_1 = 0.3 m,
    alpha = 10 and beta = 0.1 in the experiments"; omega_r 1 in the same room, 0.8 otherwise)."""

    omega_1: float = 5.0
    omega_2: float = 1.0
    d_tilde_1: float = 0.3
    alpha: float = 10.0
    beta: float = 0.1
    omega_r_same_room: float = 1.0
    omega_r_other_room: float = 0.8


def f(d_tilde: float, p: PriorityParams = PriorityParams()) -> float:
    """f(d~): exp(alpha (d~ - d~_1)) below d~_1 (too close: distorted views), exp(-beta (d~ - d~_1))
    at or above it (confidence decays slowly with depth)."""
    if d_tilde < p.d_tilde_1:
        return math.exp(p.alpha * (d_tilde - p.d_tilde_1))
    return math.exp(-p.beta * (d_tilde - p.d_tilde_1))


def priority_rating(
    ss: float, d: float, d_tilde: float, same_room: bool, p: PriorityParams = PriorityParams()
) -> float:
    """P_R = omega_r * omega_1 * ss * f(d~) / (1 + omega_2 * d)."""
    omega_r = p.omega_r_same_room if same_room else p.omega_r_other_room
    return omega_r * p.omega_1 * ss * f(d_tilde, p) / (1.0 + p.omega_2 * d)


@dataclass(frozen=True)
class Candidate:
    """A candidate target ct: its carrier cr_1, SBERT similarity ss to the target, mean
    observation depth d~ and position."""

    id: int
    carrier: int
    ss: float
    d_tilde: float
    xy: tuple[float, float]


@dataclass(frozen=True)
class State:
    """(CR_t, CT_t, F_t); L_t is the robot's pose, passed to ``pi`` where needed."""

    CR: frozenset[int]
    CT: Mapping[int, Candidate]
    F: bool = False


@dataclass(frozen=True)
class Action:
    """``kind`` is "stop", "explore" (``target`` a carrier) or "goto" (``target`` a candidate)."""

    kind: str
    target: int | None = None


STOP = Action("stop")


def pi(state: State, rating: Callable[[Candidate], float], choose_carrier: Callable[[frozenset[int]], int]) -> Action:
    """The policy: Stop, Goto(argmax P_R) or Explore(the language model's carrier)."""
    if state.F or not state.CR:
        return STOP
    if state.CT:
        best = max(state.CT.values(), key=lambda ct: (rating(ct), -ct.id))
        return Action("goto", best.id)
    return Action("explore", choose_carrier(state.CR))


def ct_star(CT: Mapping[int, Candidate], CR_observed: Collection[int]) -> dict[int, Candidate]:
    """CT_t*: CT_t without the candidates carried by a carrier of CR_observed."""
    return {k: ct for k, ct in CT.items() if ct.carrier not in CR_observed}


def observe(state: State, CR_observed: Collection[int], CT_new: Mapping[int, Candidate]) -> State:
    """The part of a transition that happens while moving: CR_t \\ CR_observed, CT_t* u CT_new
    (new candidates only on carriers still in CR_t)."""
    CR = state.CR - frozenset(CR_observed)
    CT = ct_star(state.CT, CR_observed)
    CT.update({k: ct for k, ct in CT_new.items() if ct.carrier in CR})
    return replace(state, CR=CR, CT=CT)


def after_explore(
    state: State, cr: int, CR_observed: Collection[int] = (), CT_new: Mapping[int, Candidate] = {}
) -> State:
    """Explore(cr) done: CR_{t+1} = CR_t \\ ({cr} u CR_observed), CT_{t+1} = CT_t* u CT_new."""
    state = observe(state, CR_observed, CT_new)
    return replace(state, CR=state.CR - {cr}, CT={k: ct for k, ct in state.CT.items() if ct.carrier != cr})


def after_goto(state: State, ct: int, CR_observed: Collection[int] = (), CT_new: Mapping[int, Candidate] = {}) -> State:
    """Goto(ct) done, ct in C(cr_1): CR_{t+1} = CR_t \\ ({cr_1} u CR_observed),
    CT_{t+1} = (CT_t* u CT_new) \\ {ct}."""
    cr_1 = state.CT[ct].carrier if ct in state.CT else None
    state = observe(state, CR_observed, CT_new)
    CT = {k: c for k, c in state.CT.items() if k != ct and c.carrier != cr_1}
    return replace(state, CR=state.CR - ({cr_1} if cr_1 is not None else set()), CT=CT)
