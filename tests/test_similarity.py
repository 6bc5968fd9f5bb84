"""SBERT similarities are the same on every machine: ``cosines`` against BLAS and torch kernels."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from openin_bench.perception.sbert import SIMILARITY_DECIMALS, cosines, get_encoder

_PRODUCTS = """
import hashlib, numpy as np
from openin_bench.perception.sbert import cosines
rng = np.random.default_rng(5)
rows = rng.standard_normal((53, 384)).astype(np.float32)
rows /= np.linalg.norm(rows, axis=1, keepdims=True)
print(hashlib.sha256(cosines(rows, rows[:7]).tobytes()).hexdigest())
"""

CAPTIONS = ["a red cup", "a black plastic phone", "a wooden chair", "a black plastic phone", "a blue book", "a phone"]
QUERIES = ["a phone", "a black phone", "something to call my mother with", "a cup", "a chair to sit on"]

_CHOICES = f"""
import json, numpy as np
from openin_bench.perception.sbert import cosines, get_encoder
e = get_encoder()
print(json.dumps([int(np.argmax(cosines(e.encode({CAPTIONS!r}), e.encode([q])[0]))) for q in {QUERIES!r}]))
"""


def _python(code: str, **env: str) -> str:
    out = subprocess.run(
        [sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True, check=True
    )
    return out.stdout.strip()


def test_equal_rows_score_equal_at_any_position_and_the_first_wins():
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((41, 384)).astype(np.float32)
    rows /= np.linalg.norm(rows, axis=1, keepdims=True)
    query = 0.5 * rows[0] + rows[1]
    query /= np.linalg.norm(query)
    for i in (2, 7, 16, 33, 40):  # block starts, middles and the remainder rows of a kernel
        rows[i] = rows[1]
    sims = cosines(rows, query)
    assert sims.dtype == np.float64 and sims.shape == (41,)
    assert len({float(sims[i]) for i in (1, 2, 7, 16, 33, 40)}) == 1
    assert int(np.argmax(sims)) == 1
    assert np.array_equal(sims, np.round(sims, SIMILARITY_DECIMALS))
    assert np.allclose(sims, rows.astype(np.float64) @ query, atol=10.0**-SIMILARITY_DECIMALS)
    pairs = [cosines(rows[i], query) for i in range(len(rows))]  # the scalar path rounds as the array one
    assert all(isinstance(p, np.float64) for p in pairs) and np.array_equal(np.array(pairs), sims)


def test_products_are_bit_equal_under_other_blas_kernels():
    here = _python(_PRODUCTS)
    for core in ("Sandybridge", "Nehalem"):
        assert _python(_PRODUCTS, OPENBLAS_CORETYPE=core) == here, core


def test_vectors_of_another_torch_kernel_make_the_same_choices(tmp_path):
    encoder = get_encoder()
    here = [int(np.argmax(cosines(encoder.encode(CAPTIONS), encoder.encode([q])[0]))) for q in QUERIES]
    assert here[0] == 5 and here[1] == 1  # "a phone" itself; of the two equal phones the first
    other = _python(
        _CHOICES, ATEN_CPU_CAPABILITY="default", OPENIN_SBERT_CACHE=str(tmp_path / "sbert.sqlite"), HF_HUB_OFFLINE="1"
    )
    assert json.loads(other) == here
