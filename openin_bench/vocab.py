"""The one vocabulary every layer may import: actions and their sizes, goal kinds and modalities,
the goal-index cap, colour names and the labels of the small objects (DESIGN.md sections 4, 6)."""

from __future__ import annotations

import numpy as np

ACTIONS = ("stop", "move_forward", "turn_left", "turn_right")
STOP, MOVE_FORWARD, TURN_LEFT, TURN_RIGHT = range(len(ACTIONS))
FORWARD_STEP_M = 0.25
TURN_STEP_RAD = np.deg2rad(30.0)

KINDS = ("semantic", "instance", "demand")  # instruction types of a goal
MODALITIES = ("text", "image", "both")  # how a goal is given
MAX_GOALS = 5  # goals per episode at most; goal indices are 0 .. MAX_GOALS - 1

# English's eleven basic colour terms (Berlin & Kay), the order colour naming breaks ties in
COLOR_NAMES = ("black", "white", "grey", "red", "orange", "yellow", "green", "blue", "purple", "pink", "brown")
COLOR_SYNONYMS = {"gray": "grey"}

# what the small objects of the homes are called (the detector's labels, the language models' vocabulary)
OBJECT_LABELS = ("cup", "mug", "bowl", "bottle", "vase", "book", "clock", "remote", "laptop", "plant", "phone", "keys")
