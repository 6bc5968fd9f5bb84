"""SAPIEN's "minimal" shader pack without the BRDF lookup table, derived once per process.

SAPIEN (svulkan2) integrates a split-sum BRDF lookup table the first time a camera's shader
pack declares ``samplerBRDFLUT``. On lavapipe that costs about 9 s of the first frame on an
idle machine and minutes on a loaded one (measured here: 200-330 s with two busy workers
beside it, against 4-5 s for this pack). The minimal pack samples the table only in
``specularIBL``, which weights the environment map; the harness sets none, so that term is
zero either way and every pixel is unchanged (``tests/test_sim.py`` renders both packs and
compares them exactly).

The pack is copied from the installed SAPIEN (so it follows its version) into a private
temporary directory with the two declarations and the one lookup removed; each edit must
match exactly once, or this fails loudly instead of rendering with a pack it does not know.
"""

from __future__ import annotations

import atexit
import functools
import os
import shutil
import tempfile
from pathlib import Path

import sapien

SAPIEN_SHADERS = Path(sapien.__file__).parent / "vulkan_shader"
STOCK_MINIMAL = SAPIEN_SHADERS / "minimal"

_EDITS = {
    "gbuffer.frag": (
        ("layout(set = 3, binding = 8) uniform sampler2D samplerBRDFLUT;\n", ""),
        (
            "  vec2 envBRDF = texture(samplerBRDFLUT, vec2(roughness, dotNV)).xy;\n",
            "  vec2 envBRDF = vec2(0.0);  // no BRDF lookup table: the environment map is black\n",
        ),
    ),
    "composite0.frag": (("layout(set = 2, binding = 8) uniform sampler2D samplerBRDFLUT;\n", ""),),
}


def _patch(path: Path, edits: tuple[tuple[str, str], ...]) -> None:
    text = path.read_text()
    for old, new in edits:
        if text.count(old) != 1:
            raise RuntimeError(
                f"{path}: SAPIEN's minimal shader changed; cannot drop the BRDF lookup table "
                f"(expected one {old.strip()!r})"
            )
        text = text.replace(old, new)
    path.write_text(text)


@functools.cache
def minimal_shader_dir() -> str:
    """The path of the derived pack (``minimal`` beside SAPIEN's ``common`` includes), made on first call."""
    root = Path(tempfile.mkdtemp(prefix="openin-shaders-"))
    atexit.register(shutil.rmtree, root, ignore_errors=True)
    shutil.copytree(SAPIEN_SHADERS / "common", root / "common")
    shutil.copytree(STOCK_MINIMAL, root / "minimal")
    for name, edits in _EDITS.items():
        _patch(root / "minimal" / name, edits)
    return os.fspath(root / "minimal")
