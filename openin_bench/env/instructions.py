"""Goals of a sequence: semantic ("a cup"), instance ("the black cup") and demand ("I'm thirsty").

The target set of a goal is every instance that satisfies it: every cup for "a cup", every
black cup for "the black cup", every cup, mug and bottle for "I'm thirsty". Image goals show
one instance (``Goal.image_target_id``); they are instance goals by nature.

Grammar (a suite's ``instruction_grammar``): 1 puts "a" before every category ("Where is a
keys?"), as the committed smoke-v0 and paper-v0 episodes were made; 2 makes the article and
verb agree with the noun ("Where are some keys?", "Find an apple.").
"""

from __future__ import annotations

import numpy as np

from ..scenes.catalog import SMALL_OBJECTS
from ..types import Furniture, Goal, SmallObject

# Demand -> categories that serve it (the paper's demand-driven instructions).
DEMANDS: dict[str, tuple[str, ...]] = {
    "I'm thirsty.": ("cup", "mug", "bottle"),
    "I want to read something.": ("book",),
    "I need to know what time it is.": ("clock",),
    "I want to change the TV channel.": ("remote",),
    "I need to call someone.": ("phone",),
    "I have some work to do on the computer.": ("laptop",),
    "I'm going out and need to lock the door.": ("keys",),
    "I want some cereal.": ("bowl",),
    "I want to put some flowers in water.": ("vase",),
    "Something green would cheer up my desk.": ("plant",),
}

SEMANTIC_TEMPLATES = ("Find {noun}.", "Go to {noun}.", "Where {be} {noun}?")
INSTANCE_TEMPLATES = (
    "Find the {color} {category}.",
    "Go to the {color} {category}.",
    "Take me to the {color} {category}.",
)
INSTANCE_ON_TEMPLATE = "Find the {color} {category} on the {carrier}."


def _pick(rng: np.random.Generator, items):
    return items[int(rng.integers(len(items)))]


def indefinite(category: str, grammar: int = 2) -> tuple[str, str]:
    """(noun phrase, verb) for a category: ("a cup", "is"), ("an apple", "is"), ("some keys", "are");
    grammar 1: ("a <category>", "is") whatever the noun."""
    if grammar == 1:
        return f"a {category}", "is"
    if category in SMALL_OBJECTS and SMALL_OBJECTS[category].plural:
        return f"some {category}", "are"
    return ("an " if category[:1] in "aeiou" else "a ") + category, "is"


def semantic_goal(index: int, category: str, objects: tuple[SmallObject, ...], rng, grammar: int = 2) -> Goal:
    targets = tuple(o.id for o in objects if o.category == category)
    noun, be = indefinite(category, grammar)
    text = _pick(rng, SEMANTIC_TEMPLATES).format(noun=noun, be=be)
    return Goal(index=index, kind="semantic", modality="text", instruction=text, target_ids=targets)


def instance_goal(
    index: int,
    target: SmallObject,
    objects: tuple[SmallObject, ...],
    modality: str,
    carriers: dict[str, Furniture],
    rng,
) -> Goal:
    """An instance goal for ``target``; text names colour and category (and, sometimes, the carrier).

    The carrier is named only when it makes the target unique: it is where the object is now,
    after relocation, which the agent cannot know from the survey.
    """
    same = tuple(o for o in objects if o.category == target.category and o.color == target.color)
    targets = tuple(o.id for o in same)
    carrier = carriers[target.carrier_id].kind
    on_same_kind = [o for o in same if carriers[o.carrier_id].kind == carrier]
    if len(same) > 1 and len(on_same_kind) == 1:
        text = INSTANCE_ON_TEMPLATE.format(color=target.color, category=target.category, carrier=carrier)
        targets = (target.id,)
    else:
        text = _pick(rng, INSTANCE_TEMPLATES).format(color=target.color, category=target.category)
    if modality == "image":
        text, targets = "", tuple(o.id for o in same)
    image_target = None if modality == "text" else target.id
    return Goal(
        index=index,
        kind="instance",
        modality=modality,
        instruction=text,
        target_ids=targets,
        image_target_id=image_target,
    )


def demand_goal(index: int, demand: str, objects: tuple[SmallObject, ...]) -> Goal:
    categories = DEMANDS[demand]
    targets = tuple(o.id for o in objects if o.category in categories)
    return Goal(index=index, kind="demand", modality="text", instruction=demand, target_ids=targets)


def available_demands(objects: tuple[SmallObject, ...]) -> list[str]:
    present = {o.category for o in objects}
    return [d for d, cats in DEMANDS.items() if present & set(cats)]
