"""What a home is made of: furniture kinds per room type and small-object categories.

Sizes come from ProcTHOR's asset database (real bounding boxes), receptacle object counts
from ProcTHOR's hand-made iTHOR scenes (both Apache-2.0, see NOTICE); meshes are the CC0
Kenney furniture kit. ``openin_bench/data/`` holds the copies.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

ROOM_TYPES = ("living room", "kitchen", "dining room", "bedroom", "bathroom", "office", "hallway")


@dataclass(frozen=True)
class FurnitureKind:
    """A kind of furniture: its label, ProcTHOR type (sizes, receptacle counts) and meshes.

    ``placement`` is "wall" (back against a wall, front into the room) or "free".
    Sizes are (width, height, depth). ``fixed_size`` replaces ProcTHOR's sizes where it has no asset of the
    type or its assets do not fit the mesh (a basin-only sink, a 2 m shelving unit).
    """

    label: str
    procthor_type: str
    meshes: tuple[str, ...]
    carrier: bool
    placement: str
    fixed_size: tuple[float, float, float] | None = None
    min_size: tuple[float, float, float] = (0.0, 0.0, 0.0)  # ProcTHOR assets outside these bounds
    max_size: tuple[float, float, float] = (9.0, 9.0, 9.0)  # do not fit the mesh (L-desks, sectionals)


FURNITURE: dict[str, FurnitureKind] = {
    k.label: k
    for k in (
        FurnitureKind("sofa", "Sofa", ("loungeSofa", "loungeDesignSofa"), True, "wall", max_size=(2.4, 1.0, 1.0)),
        FurnitureKind("armchair", "ArmChair", ("loungeChair",), True, "wall", max_size=(1.1, 1.0, 1.0)),
        FurnitureKind(
            "coffee table",
            "CoffeeTable",
            ("tableCoffee", "tableCoffeeSquare"),
            True,
            "free",
            min_size=(0.6, 0.3, 0.4),
            max_size=(1.4, 0.55, 0.9),
        ),
        FurnitureKind(
            "side table",
            "SideTable",
            ("sideTable", "sideTableDrawers"),
            True,
            "wall",
            min_size=(0.4, 0.4, 0.3),
            max_size=(1.1, 0.9, 0.7),
        ),
        FurnitureKind("tv stand", "TVStand", ("cabinetTelevision",), True, "wall"),
        FurnitureKind("shelf", "ShelvingUnit", ("bookcaseOpenLow",), True, "wall", (0.9, 0.85, 0.4)),
        FurnitureKind(
            "dining table",
            "DiningTable",
            ("table", "tableCloth", "tableRound"),
            True,
            "free",
            min_size=(1.2, 0.65, 0.7),
            max_size=(2.2, 0.85, 1.2),
        ),
        FurnitureKind(
            "counter", "CounterTop", ("kitchenCabinet", "kitchenCabinetDrawer"), True, "wall", (1.6, 0.92, 0.62)
        ),
        FurnitureKind("kitchen island", "CounterTop", ("kitchenBar",), True, "free", (1.4, 0.92, 0.7)),
        FurnitureKind("desk", "Desk", ("desk",), True, "wall", min_size=(0.9, 0.65, 0.45), max_size=(1.8, 0.85, 0.9)),
        FurnitureKind(
            "bed", "Bed", ("bedDouble", "bedSingle"), True, "wall", min_size=(1.2, 0.4, 1.9), max_size=(2.1, 1.0, 2.4)
        ),
        FurnitureKind("nightstand", "SideTable", ("cabinetBedDrawerTable",), True, "wall", (0.5, 0.55, 0.45)),
        FurnitureKind("dresser", "Dresser", ("cabinetBedDrawer",), True, "wall", max_size=(1.6, 1.1, 0.7)),
        FurnitureKind("bathroom cabinet", "Dresser", ("kitchenCabinet",), True, "wall", (0.9, 0.85, 0.5)),
        FurnitureKind("fridge", "Fridge", ("kitchenFridge",), False, "wall"),
        FurnitureKind("stove", "Stove", ("kitchenStove",), False, "wall", (0.76, 0.92, 0.66)),
        FurnitureKind("toilet", "Toilet", ("toilet",), False, "wall"),
        FurnitureKind("bathtub", "Bathtub", ("bathtub",), False, "wall", (1.6, 0.55, 0.75)),
        FurnitureKind("sink", "Sink", ("bathroomSink",), False, "wall", (0.6, 0.9, 0.5)),
        FurnitureKind("chair", "Chair", ("chair",), False, "free"),
        FurnitureKind("floor lamp", "FloorLamp", ("lampRoundFloor",), False, "wall"),
        FurnitureKind("plant pot", "HousePlant", ("pottedPlant",), False, "wall", (0.45, 1.2, 0.45)),
    )
}

# Per room type: (furniture label, min count, max count). The first entries are placed first.
ROOM_FURNITURE: dict[str, tuple[tuple[str, int, int], ...]] = {
    "living room": (
        ("sofa", 1, 1),
        ("coffee table", 1, 1),
        ("tv stand", 1, 1),
        ("side table", 1, 2),
        ("armchair", 0, 1),
        ("shelf", 0, 1),
        ("floor lamp", 0, 1),
        ("plant pot", 0, 1),
    ),
    "kitchen": (("counter", 1, 2), ("fridge", 1, 1), ("stove", 1, 1), ("kitchen island", 0, 1), ("shelf", 0, 1)),
    "dining room": (("dining table", 1, 1), ("side table", 0, 1), ("shelf", 0, 1), ("plant pot", 0, 1)),
    "bedroom": (("bed", 1, 1), ("nightstand", 1, 2), ("dresser", 0, 1), ("desk", 0, 1), ("armchair", 0, 1)),
    "bathroom": (("toilet", 1, 1), ("sink", 1, 1), ("bathroom cabinet", 1, 1), ("bathtub", 0, 1)),
    "office": (("desk", 1, 1), ("shelf", 1, 2), ("side table", 0, 1), ("armchair", 0, 1)),
    "hallway": (("side table", 1, 1), ("shelf", 0, 1), ("plant pot", 0, 1)),
}


@dataclass(frozen=True)
class ObjectCategory:
    """A small-object category, its ProcTHOR type, colours it comes in, and its mesh family."""

    name: str
    procthor_type: str
    colors: tuple[str, ...]
    max_dimension: float  # ProcTHOR assets larger than this (m) are not used for this category
    plural: bool = False  # the name is a plural noun ("keys"): "some keys", "Where are ..."


SMALL_OBJECTS: dict[str, ObjectCategory] = {
    c.name: c
    for c in (
        ObjectCategory("cup", "Cup", ("white", "red", "blue", "black", "green", "yellow"), 0.2),
        ObjectCategory("mug", "Mug", ("white", "black", "red", "blue", "yellow", "green"), 0.2),
        ObjectCategory("bowl", "Bowl", ("white", "blue", "green", "red", "grey"), 0.3),
        ObjectCategory("bottle", "Bottle", ("green", "blue", "yellow", "white", "red"), 0.35),
        ObjectCategory("vase", "Vase", ("blue", "white", "red", "green", "yellow", "purple"), 0.35),
        ObjectCategory("book", "Book", ("red", "blue", "green", "black", "yellow", "white", "grey"), 0.45),
        ObjectCategory("clock", "AlarmClock", ("blue", "black", "white", "red", "yellow"), 0.25),
        ObjectCategory("remote", "RemoteControl", ("black", "grey", "white"), 0.25),
        ObjectCategory("laptop", "Laptop", ("grey", "black", "white"), 0.45),
        ObjectCategory("plant", "HousePlant", ("green",), 0.45),
        ObjectCategory("phone", "CellPhone", ("black", "white", "blue", "pink"), 0.2),
        ObjectCategory("keys", "KeyChain", ("yellow", "grey", "red"), 0.15, plural=True),
    )
}


def furniture_sizes(kind: FurnitureKind) -> tuple[tuple[float, float, float], ...]:
    """Candidate (width, height, depth) sizes of a furniture kind."""
    if kind.fixed_size is not None:
        return (kind.fixed_size,)
    sizes = tuple(
        s
        for s in asset_sizes(kind.procthor_type)
        if all(lo <= v <= hi for lo, v, hi in zip(kind.min_size, s, kind.max_size))
    )
    if not sizes:
        raise ValueError(f"no ProcTHOR asset of type {kind.procthor_type} fits {kind.label}")
    return sizes


def _data_json(name: str):
    return json.loads(resources.files("openin_bench.data").joinpath("procthor", name).read_text())


@lru_cache(maxsize=None)
def asset_sizes(procthor_type: str, max_dimension: float = 1e9) -> tuple[tuple[float, float, float], ...]:
    """Real (width, height, depth) bounding boxes of ProcTHOR assets of a type, in metres."""
    sizes = []
    for asset in _data_json("asset-database.json").get(procthor_type, []):
        bb = asset["boundingBox"]
        size = (round(bb["x"], 3), round(bb["y"], 3), round(bb["z"], 3))
        if max(size) <= max_dimension and min(size) > 0:
            sizes.append(size)
    return tuple(sorted(sizes))


@lru_cache(maxsize=None)
def receptacle_weights(procthor_type: str) -> tuple[tuple[str, float], ...]:
    """(category, weight) of our small-object categories on a receptacle type (ProcTHOR counts)."""
    counts = _data_json("receptacles.json").get(procthor_type, {})
    weights = [
        (c.name, float(counts[c.procthor_type]["count"])) for c in SMALL_OBJECTS.values() if c.procthor_type in counts
    ]
    return tuple(weights)
