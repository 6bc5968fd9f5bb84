"""The import layering of DESIGN.md section 10.3, read from the package's source with ast."""

from __future__ import annotations

import ast
from pathlib import Path

import openin_bench
from openin_bench.scenes.catalog import SMALL_OBJECTS
from openin_bench.scenes.colors import OBJECT_COLORS
from openin_bench.vocab import COLOR_NAMES, OBJECT_LABELS

PACKAGE = Path(openin_bench.__file__).parent

# Layers, lowest first: a part may import the parts of lower layers, and of its own layer only
# along the edges in PEERS. DESIGN.md: types, vocab <- scenes, perception, nav, llm <- maps <-
# agents; sim <- env <- runner <- viz, cli; results (the DataFrame view of a run) reads runner;
# the maniskill extra on top.
LAYERS = (
    {"openin_bench", "types", "vocab"},
    {"codec", "datadirs", "fsutil", "jit", "validation", "metrics"},
    {"scenes", "perception", "nav", "llm"},
    {"maps", "sim"},
    {"agents"},
    {"env"},
    {"runner"},
    {"viz", "query", "results"},
    {"cli", "maniskill"},  # maniskill: the optional extra, imported by nothing of the core
)
PEERS = {("scenes", "nav"), ("llm", "perception"), ("query", "viz")}
NEVER = {"agents": {"sim", "scenes", "env"}, "maps": {"sim", "scenes", "env"}}  # DESIGN.md: agents see no scene


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _is_module(name: str) -> bool:
    return (PACKAGE / f"{name}.py").exists() or (PACKAGE / name / "__init__.py").exists()


def _imports(path: Path) -> set[str]:
    """The ``openin_bench`` modules a file imports (relative imports resolved)."""
    package = ["openin_bench", *path.relative_to(PACKAGE).parent.parts]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            if module == "openin_bench":  # ``from openin_bench import x``: a submodule or a name of the root
                found |= {f"{module}.{a.name}" if _is_module(a.name) else module for a in node.names}
            else:
                found.add(module)
    return {m for m in found if m == "openin_bench" or m.startswith("openin_bench.")}


def _edges() -> set[tuple[str, str, str]]:
    edges = set()
    for path in PACKAGE.rglob("*.py"):
        source = _part("openin_bench." + ".".join(path.relative_to(PACKAGE).with_suffix("").parts))
        for module in _imports(path):
            target = _part(module)
            if target != source:
                edges.add((source, target, str(path.relative_to(PACKAGE))))
    return edges


def _layer(part: str) -> int:
    return next(i for i, layer in enumerate(LAYERS) if part in layer)


def test_every_part_of_the_package_has_a_layer():
    parts = {
        p.stem
        for p in PACKAGE.iterdir()
        if (p.suffix == ".py" and p.stem != "__init__") or (p / "__init__.py").exists()
    } - {"data"}
    assert parts <= set().union(*LAYERS), f"parts without a layer: {sorted(parts - set().union(*LAYERS))}"


def test_no_part_imports_a_layer_above_its_own():
    bad = sorted(
        f"{file}: {source} -> {target}"
        for source, target, file in _edges()
        if _layer(target) > _layer(source)
        or (_layer(target) == _layer(source) and (source, target) not in PEERS)
        or target in NEVER.get(source, ())
    )
    assert not bad, "imports against DESIGN.md's layering:\n" + "\n".join(bad)


def test_the_layering_test_sees_imports():
    edges = {(s, t) for s, t, _ in _edges()}
    assert ("env", "sim") in edges and ("agents", "nav") in edges and ("runner", "openin_bench") in edges


def test_the_vocabulary_names_what_the_homes_hold():
    assert tuple(SMALL_OBJECTS) == OBJECT_LABELS
    assert set(OBJECT_COLORS) == set(COLOR_NAMES)
    assert {c for category in SMALL_OBJECTS.values() for c in category.colors} <= set(COLOR_NAMES)
