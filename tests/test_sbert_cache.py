"""The on-disk SBERT vector cache: exact float32 round trips per stack, shared by processes,
damaged rows replaced, bad paths one line; an encoder reading it gives the model's own bits."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from openin_bench.perception.sbert import DIM, TextEncoder, get_encoder, vector_cache_problem
from openin_bench.perception.sbert_cache import VectorCache, VectorCacheError, stack_tag
from openin_bench.runner.preflight import PreflightError, preflight


def _vectors(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(n, DIM)).astype(np.float32)


def test_stack_tag_names_the_procedure_and_the_weights(tmp_path):
    """A changed encoding procedure or other weights must not read the old vectors."""
    weights = tmp_path / "w.bin"
    weights.write_bytes(b"a")
    tag = stack_tag(weights, 1)
    assert stack_tag(weights, 1) == tag and stack_tag(weights, 2) != tag
    weights.write_bytes(b"b")
    assert stack_tag(weights, 1) != tag


def test_stack_tag_names_torchs_kernel_override_without_importing_torch(tmp_path):
    """Another forced kernel level computes other bits; reading the tag must not cost torch's import."""
    weights = tmp_path / "w.bin"
    weights.write_bytes(b"a")
    code = (
        "import sys; from pathlib import Path; from openin_bench.perception.sbert_cache import stack_tag; "
        f"print(stack_tag(Path({str(weights)!r}), 1)); print('torch' in sys.modules)"
    )

    def tag(**env) -> list[str]:
        out = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return out.stdout.split("\n")[:2]

    here, default = tag(ATEN_CPU_CAPABILITY=""), tag(ATEN_CPU_CAPABILITY="default")
    assert here[1] == default[1] == "False"  # torch not imported
    assert here[0] != default[0] and here[0] == tag(ATEN_CPU_CAPABILITY="")[0]


def test_vectors_round_trip_bit_for_bit_per_stack_tag(tmp_path):
    store, other = VectorCache(tmp_path / "v.sqlite", "stack-a", DIM), VectorCache(tmp_path / "v.sqlite", "b", DIM)
    vectors = _vectors(20, 1)
    vectors[0, :3] = [np.float32(1e-45), -0.0, np.nextafter(np.float32(1), np.float32(2))]  # odd bits survive
    for k, v in enumerate(vectors):
        store.put(f"text {k}", v)
    loaded = store.load()
    assert sorted(loaded) == sorted(f"text {k}" for k in range(20)) and len(store) == 20
    for k, v in enumerate(vectors):
        assert loaded[f"text {k}"].tobytes() == v.tobytes() == store.get(f"text {k}").tobytes()
        assert not loaded[f"text {k}"].flags.writeable
    assert other.load() == {} and other.get("text 0") is None  # another stack never reads them
    store.put("text 0", vectors[1])  # first writer wins: a well-formed row is kept
    assert store.get("text 0").tobytes() == vectors[0].tobytes()


def test_a_damaged_row_is_ignored_then_replaced(tmp_path):
    store = VectorCache(tmp_path / "v.sqlite", "s", DIM)
    with sqlite3.connect(store.path) as con:
        con.execute("INSERT INTO vectors VALUES ('s', 'cut', ?)", (b"\x00" * 17,))
    assert store.get("cut") is None and "cut" not in store.load()
    v = _vectors(1, 2)[0]
    store.put("cut", v)
    assert store.get("cut").tobytes() == v.tobytes()
    with pytest.raises(ValueError, match="expected 384"):
        store.put("short", v[:10])


def test_bad_paths_are_one_line(tmp_path, monkeypatch):
    (tmp_path / "dir.sqlite").mkdir()
    (tmp_path / "text.sqlite").write_text("not a database\n")
    for name, words in (("dir.sqlite", "is a directory"), ("text.sqlite", "is not an SQLite database")):
        with pytest.raises(VectorCacheError, match=words) as error:
            VectorCache(tmp_path / name, "s", DIM)
        assert "\n" not in str(error.value) and name in str(error.value)
        monkeypatch.setenv("OPENIN_SBERT_CACHE", str(tmp_path / name))
        assert vector_cache_problem().startswith("OPENIN_SBERT_CACHE: ") and words in vector_cache_problem()
        with pytest.raises(PreflightError, match="OPENIN_SBERT_CACHE"):
            preflight([])
    monkeypatch.setenv("OPENIN_SBERT_CACHE", "off")
    assert vector_cache_problem() is None


WRITER = """
import sys
import numpy as np
from openin_bench.perception.sbert_cache import VectorCache
path, stride = sys.argv[1], int(sys.argv[2])
store, vectors = VectorCache(path, "s", 384), np.random.default_rng(0).normal(size=(150, 384)).astype(np.float32)
for k in range(150):  # both writers store the same vectors, in different orders
    store.put(f"text {k * stride % 150}", vectors[k * stride % 150])
"""


def test_two_processes_write_one_file_at_once(tmp_path):
    path = str(tmp_path / "v.sqlite")
    VectorCache(path, "s", DIM)
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, path, str(stride)]) for stride in (1, 7)]
    assert [w.wait(120) for w in writers] == [0, 0]
    loaded, want = VectorCache(path, "s", DIM).load(), _vectors(150, 0)
    assert len(loaded) == 150 and all(loaded[f"text {k}"].tobytes() == want[k].tobytes() for k in range(150))


def test_an_encoder_on_disk_gives_the_models_bits_and_shares_them(tmp_path, monkeypatch):
    """Written by one encoder, read by the next (another process's view) without the model; equal
    to what the memory-only encoder computes. A text another process stored later is read too."""
    monkeypatch.setenv("OPENIN_SBERT_CACHE", str(tmp_path / "v.sqlite"))
    texts = ["a teal kettle on the disk", "an ochre scarf on the disk"]
    first = TextEncoder()
    assert first.encode(texts).shape == (2, DIM) and first.encoded == 2
    second = TextEncoder()  # preloads the file
    second._encode_alone = None  # the model must not be asked
    got = second.encode(texts)
    assert second.encoded == 0 and second.from_disk == 0
    fresh = np.stack([get_encoder()._encode_alone(t) for t in texts])  # memory-only (tests' default)
    assert got.tobytes() == fresh.tobytes()
    first.encode(["a lilac umbrella on the disk"])  # stored after ``second`` started
    late = ["a lilac umbrella on the disk"]
    assert second.encode(late).tobytes() == first.encode(late).tobytes()
    assert second.from_disk == 1 and second.encoded == 0


def test_an_encoder_whose_disk_fails_warns_once_and_goes_on_in_memory(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENIN_SBERT_CACHE", str(tmp_path / "v.sqlite"))
    encoder = TextEncoder()
    (tmp_path / "v.sqlite").unlink()
    (tmp_path / "v.sqlite").mkdir()  # the file is gone, a directory in its place
    with pytest.warns(RuntimeWarning, match="given up"):
        v = encoder.encode(["a kettle after the disk failed"])
    assert encoder.disk is None and encoder.encoded == 1
    assert v[0].tobytes() == get_encoder()._encode_alone("a kettle after the disk failed").tobytes()


ENCODE_CACHED = """
import sys
from openin_bench.perception.sbert import TextEncoder
encoder = TextEncoder()
encoder.encode([sys.argv[1]])
print(encoder.encoded, "sentence_transformers" in sys.modules)
"""


def test_a_process_whose_texts_are_on_disk_never_loads_the_model(tmp_path):
    """The first process encodes (imports sentence-transformers, ~10 s); the next one finds the text
    on disk and never imports it."""
    env = {**os.environ, "OPENIN_SBERT_CACHE": str(tmp_path / "v.sqlite")}
    run = lambda: subprocess.run(  # noqa: E731
        [sys.executable, "-c", ENCODE_CACHED, "a teal kettle in another process"],
        env=env, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    assert run() == ["1", "True"]
    assert run() == ["0", "False"]
