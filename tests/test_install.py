"""The wheel: built from the sources alone, installed into a fresh venv, run from another directory."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from conftest import write_plugin

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("openin_bench", "tasks", "scenes", "baselines", "pyproject.toml", "setup.py", "README.md", "NOTICE")


def run(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, **kwargs)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv, log of the wheel build): the wheel built with setuptools' PEP 517 backend, installed
    without dependencies into a venv that borrows this interpreter's packages (not its openin_bench)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(ROOT / name, src / name)
    build = run(
        sys.executable, "-c", "from setuptools import build_meta; print(build_meta.build_wheel('../dist'))", cwd=src
    )
    assert build.returncode == 0, build.stderr
    venv = tmp / "venv"
    assert run(sys.executable, "-m", "venv", "--without-pip", venv).returncode == 0
    (next(venv.glob("lib/python*/site-packages")) / "borrowed.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    wheel = tmp / "dist" / build.stdout.split()[-1]
    install = run(
        sys.executable,
        "-m",
        "pip",
        "--python",
        venv / "bin" / "python",
        "install",
        "--no-deps",
        "--no-index",
        "-q",
        wheel,
    )
    assert install.returncode == 0, install.stderr
    return venv, build.stdout + build.stderr


def test_the_wheel_builds_without_deprecation_warnings(installed):
    _, log = installed
    assert "Deprecat" not in log and "deprecat" not in log


def test_the_installed_wheel_runs_a_suite_and_a_plugin_from_anywhere(installed, tmp_path):
    venv, _ = installed
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    plugin = write_plugin(tmp_path / "site")
    env = {k: v for k, v in os.environ.items() if not k.startswith("OPENIN_") and k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(plugin)
    where = run(
        venv / "bin" / "python", "-c", "import openin_bench; print(openin_bench.__file__)", cwd=elsewhere, env=env
    )
    assert Path(where.stdout.strip()).is_relative_to(venv), where.stdout + where.stderr
    listed = run(venv / "bin" / "openin-bench", "agents", cwd=elsewhere, env=env)
    assert listed.returncode == 0 and any(line.startswith("turner ") for line in listed.stdout.splitlines())
    assert "oracle" in listed.stdout.splitlines()[-1]  # the shipped baseline configs
    out = tmp_path / "x"
    ran = run(
        venv / "bin" / "openin-bench",
        "run",
        "suite",
        "smoke-v0",
        "--agents",
        "oracle,turner",
        "--out",
        out,
        "--pictures",
        "0",
        cwd=elsewhere,
        env=env,
    )
    assert ran.returncode == 0, ran.stdout + ran.stderr
    lines = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert sorted((line["agent_label"], line["status"]) for line in lines) == (
        [("oracle", "ok")] * 4 + [("turner", "ok")] * 4
    )
    assert all(g["success"] for line in lines if line["agent_label"] == "oracle" for g in line["record"]["goals"])
