"""Faults on the runner side, driven through the CLI: damaged run directories are reported with file
and line and set aside, user errors are one line with exit code 2, Ctrl-C stops a run without a
traceback, and a 2-worker run killed with SIGKILL at 10 seeded moments resumes to every job once
with the records of an uninterrupted run. Nothing already written changes."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from conftest import GATED_MODULE, write_plugin
from test_runner_fixtures import finished_records, record, reference_run, result, write_run
from typer.testing import CliRunner

from openin_bench.agents.registry import AgentConfig
from openin_bench.cli import app
from openin_bench.cli.errors import INTERRUPTED_EXIT, TERMINATED_EXIT
from openin_bench.datadirs import shipped_dir
from openin_bench.env.episodes import fingerprint
from openin_bench.env.suite import load_suite
from openin_bench.runner.leaderboard import read_csv
from openin_bench.runner.store import ResultStore

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "openin_bench.cli"]
ORACLE = AgentConfig("oracle", "oracle", {})
ORACLE_JOBS = 4  # smoke-v0: 4 episodes
HANG_GUARD_S = 900


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under ``directory`` with its bytes: what "nothing already written changed" compares."""
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def two_episode_run(directory: Path) -> Path:
    write_run(directory, [(ORACLE, "scene_1/00", record("scene_1/00", [True, False]), True)])
    return directory


def append(path: Path, data: bytes) -> None:
    with open(path, "ab") as f:
        f.write(data)


# ---------------------------------------------------------------- damaged run directories


@pytest.mark.parametrize(
    "damage, message",
    [
        (b'{"hello": "world"}\n', "line 2: not a record (no job_id); set aside"),
        (b"[1, 2]\n", "line 2: not a record (not a JSON object); set aside"),
        (b"not json at all\n", "line 2: not JSON; set aside"),
    ],
)
def test_a_foreign_line_is_reported_and_set_aside(tmp_path, damage, message):
    run = two_episode_run(tmp_path / "run")
    append(run / "episodes.jsonl", damage)
    write_run(run, [(ORACLE, "scene_1/01", record("scene_1/01", [True, True]), True)])  # line 3
    before = snapshot(run)
    res = CliRunner().invoke(app, ["leaderboard", str(run), "--out", str(tmp_path / "lb.csv")])
    assert res.exit_code == 0, res.output
    assert f"warning: {run / 'episodes.jsonl'}: {message}" in res.output
    (row,) = read_csv(tmp_path / "lb.csv")
    assert (row["episodes"], row["goals"], row["SR"]) == (2, 4, 0.75)
    assert snapshot(run) == before


def test_a_torn_last_line_is_reported_and_plot_and_report_go_on(tmp_path):
    run = two_episode_run(tmp_path / "run")
    append(run / "episodes.jsonl", b'{"job_id":"0123456789abcdef","status":"ok","rec')
    before = snapshot(run)
    for command, out in (
        ["plot", tmp_path / "plots"],
        ["report", tmp_path / "report.html"],
        ["leaderboard", tmp_path / "lb.csv"],
    ):
        res = CliRunner().invoke(app, [command, str(run), "--out", str(out)])
        assert res.exit_code == 0, res.output
        assert res.output.count("line 2: incomplete (a run killed mid-write, or writing now); set aside") == 1
        assert "Traceback" not in res.output
    assert snapshot(run) == before
    assert (tmp_path / "report.html").stat().st_size > 0 and len(list((tmp_path / "plots").glob("*.png"))) == 3


def test_resume_goes_on_past_a_truncated_config_and_a_foreign_line(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(reference_run()[0], run)
    config = (run / "config.json").read_bytes()
    (run / "config.json").write_bytes(config[: len(config) // 2])
    append(run / "episodes.jsonl", b'{"note": "hand-written"}\n')
    lines = (run / "episodes.jsonl").read_bytes()
    res = subprocess.run(
        CLI + ["run", "suite", "smoke-v0", "--agents", "oracle,random", "--out", str(run)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=HANG_GUARD_S,
    )
    assert res.returncode == 0, res.stderr
    assert "8 jobs, 8 already finished, 0 ran, 0 failed" in res.stdout
    torn_at = config[: len(config) // 2].count(b"\n") + 1  # the line the truncated JSON ends in
    assert f"warning: {run / 'config.json'}: line {torn_at}: not valid JSON" in res.stderr
    foreign = lines.count(b"\n")
    assert f"{run / 'episodes.jsonl'}: line {foreign}: not a record (no job_id)" in res.stderr
    assert "Traceback" not in res.stderr
    assert (run / "config.json.damaged").read_bytes() == config[: len(config) // 2]
    assert json.loads((run / "config.json").read_text())["suite"]["name"] == "smoke-v0"
    assert (run / "episodes.jsonl").read_bytes() == lines


def test_leaderboard_writes_beside_the_run_by_default_never_the_committed_csv(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where ``results/leaderboard.csv`` would be
    run = two_episode_run(tmp_path / "run")
    res = CliRunner().invoke(app, ["leaderboard", str(run)])
    assert res.exit_code == 0, res.output
    assert res.output.strip().splitlines()[-1] == str(run / "leaderboard.csv")
    (row,) = read_csv(run / "leaderboard.csv")
    assert (row["agent"], row["goals"]) == ("oracle", 2)
    assert not (tmp_path / "results").exists()
    res = CliRunner().invoke(app, ["leaderboard", str(tmp_path / "nowhere")])
    assert res.exit_code == 2 and not (tmp_path / "nowhere").exists()


# ---------------------------------------------------------------- user errors: one line, exit 2


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "suite", "smoke-v0", "--agents", "oracle", "--out", "{file}"], "{file}: is a file, not a directory"),
        (
            ["run", "suite", "smoke-v0", "--agents", "", "--out", "{tmp}/run2"],
            "no agents to run (--agents is empty): name baselines or agents, or all",
        ),
        (
            ["run", "episode", "smoke-v0", "scene_1/00", "--agent", "oracle,random"],
            "--agent 'oracle,random': takes one agent, got 2 (`run suite --agents` runs several)",
        ),
        (["leaderboard", "{run}", "--out", "{dir}"], "{dir}: is a directory, not a file"),
        (["report", "{run}", "--out", "{dir}"], "{dir}: is a directory, not a file"),
        (["plot", "{run}", "--out", "{file}"], "{file}: is a file, not a directory"),
        (["scenes", "generate", "--seed", "3", "--out", "{dir}"], "{dir}: is a directory, not a file"),
        (["compare", "{run}", "--against", "{tmp}/bad.csv"], "{tmp}/bad.csv: line 2: column SR: 'abc' is not a number"),
    ],
)
def test_user_errors_are_one_line_exit_2_and_write_nothing(tmp_path, args, message):
    run = two_episode_run(tmp_path / "run")
    (tmp_path / "file").write_text("mine\n")
    (tmp_path / "dir").mkdir()
    assert CliRunner().invoke(app, ["leaderboard", str(run), "--out", str(tmp_path / "good.csv")]).exit_code == 0
    text = (tmp_path / "good.csv").read_text().splitlines()
    head, first = text[0].split(","), text[1].split(",")
    first[head.index("SR")] = "abc"
    (tmp_path / "bad.csv").write_text("\n".join([text[0], ",".join(first)]) + "\n")
    before = snapshot(tmp_path)
    names = {"tmp": tmp_path, "run": run, "file": tmp_path / "file", "dir": tmp_path / "dir"}
    res = CliRunner().invoke(app, [a.format(**names) for a in args])
    assert res.exit_code == 2, res.output
    assert res.output.strip().splitlines() == [f"error: {message.format(**names)}"]
    assert snapshot(tmp_path) == before  # no temporary file left behind either


@pytest.mark.parametrize(
    "args, where",
    [
        (["leaderboard", "{run}", "--out", "{ro}/lb.csv"], "{ro}"),
        (["scenes", "generate", "--seed", "3", "--out", "{ro}/home.json"], "{ro}"),
        (["run", "suite", "smoke-v0", "--agents", "oracle", "--out", "{ro}/run"], "{ro}/run"),
    ],
)
def test_a_read_only_file_system_is_one_line(tmp_path, args, where):
    """A real read-only mount (tmpfs, in a private mount namespace of the child only)."""
    run = two_episode_run(tmp_path / "run")
    ro = tmp_path / "ro"
    ro.mkdir()
    command = [a.format(run=run, ro=ro) for a in args]
    res = subprocess.run(
        ["unshare", "-m", "sh", "-c", 'mount -t tmpfs -o ro,size=1m tmpfs "$0" && exec "$@"', str(ro), *CLI, *command],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().splitlines() == [
        f"error: {where.format(ro=ro)}: cannot write here (Read-only file system)"
    ]
    assert list(ro.iterdir()) == []


# ---------------------------------------------------------------- interrupted runs


def _complete_lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _command(out: Path) -> list[str]:
    return CLI + ["run", "suite", "smoke-v0", "--agents", "oracle", "--workers", "2", "--out", str(out)]


def _start(out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        _command(out), cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def _wait_for_lines(proc: subprocess.Popen, path: Path, n: int) -> bool:
    """Wait until ``path`` holds ``n`` complete lines; False if the run ended first."""
    deadline = time.monotonic() + HANG_GUARD_S
    while _complete_lines(path) < n:
        if proc.poll() is not None:
            return False
        assert time.monotonic() < deadline, "no progress"
        time.sleep(0.05)
    return True


def _oracle_reference() -> dict:
    out = reference_run()[0]
    oracle = {line["job_id"] for line in ResultStore(out).view().values() if line["agent_label"] == "oracle"}
    return {jid: r for jid, r in finished_records(out).items() if jid in oracle}


def test_ten_seeded_kills_resume_to_every_job_once_and_the_uninterrupted_records(tmp_path):
    """Each round starts the run and SIGKILLs its process group at a seeded moment: either early
    (during start-up and the first jobs) or just after the store gains its next line (mid-write or
    between jobs). Then one last uninterrupted rerun."""
    out, rng = tmp_path / "run", np.random.default_rng(12)
    store_path = out / "episodes.jsonl"
    kills = 0

    def written() -> bytes:  # a kill during start-up may come before the store exists
        return store_path.read_bytes() if store_path.exists() else b""

    for _ in range(10):
        complete = written()[: written().rfind(b"\n") + 1]
        proc = _start(out)
        try:
            if rng.random() < 0.5:
                time.sleep(rng.uniform(0.2, 6.0))
            elif _wait_for_lines(proc, store_path, _complete_lines(store_path) + 1):
                time.sleep(rng.uniform(0.0, 1.0))
            kills += proc.poll() is None
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        finally:
            proc.communicate()
        assert written().startswith(complete)  # complete lines already written stay
    assert kills >= 5  # most rounds were really cut short
    res = subprocess.run(_command(out), cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert res.returncode == 0, res.stderr
    lines = ResultStore(out).lines()
    assert len(lines) == ORACLE_JOBS and Counter(x["job_id"] for x in lines).most_common(1)[0][1] == 1
    assert finished_records(out) == _oracle_reference()


# ---------------------------------------------------------------- stopped runs: Ctrl-C, SIGTERM, a killed parent

TINY_JOBS = 3  # ``tiny_suite``: 3 one-goal episodes, one agent
STOP_GUARD_S = 300  # a hang guard, not a timing test: one stop under load plus concurrent first compiles took >120 s


@pytest.fixture(scope="module")
def tiny_suite(tmp_path_factory) -> Path:
    """smoke-v0's scene_1 alone, 3 one-goal sequences at 64x48, its episodes made once per module."""
    from openin_bench.env.episodes import generate_episodes, save_episodes
    from openin_bench.env.suite import load_suite

    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    text = (shipped_dir("suites") / "smoke-v0.yaml").read_text()
    for old, new in (
        ("name: smoke-v0", "name: tiny"),
        ("{width: 160, height: 120}", "{width: 64, height: 48}"),
        ("goals_per_sequence: [3, 3]", "goals_per_sequence: [1, 1]"),
        ("  - {scene: scene_2, sequences: 2}\n", ""),
        ("{scene: scene_1, sequences: 2}", "{scene: scene_1, sequences: 3}"),
    ):
        assert old in text
        text = text.replace(old, new)
    path.write_text(text)
    suite = load_suite(str(path))
    save_episodes(suite, generate_episodes(suite))
    return path


@pytest.fixture
def gated(tmp_path, tiny_suite):
    """A ``GatedRun``, its leftovers killed after the test."""
    run = GatedRun(tmp_path, tiny_suite)
    yield run
    run.kill_leftovers()


class GatedRun:
    """``tiny_suite`` with the plug-in agent ``gated`` (conftest ``GATED_MODULE``) on one worker (each
    worker more costs its start-up, ~10 s on a loaded machine): the first job finishes, the next waits
    for ``gate/open``, so the run is surely mid-job."""

    def __init__(self, tmp_path: Path, suite: Path, executor: str = "local"):
        self.gate, self.out, baselines = tmp_path / "gate", tmp_path / "run", tmp_path / "baselines"
        self.gate.mkdir()
        baselines.mkdir()
        (baselines / "gated.yaml").write_text(f"agent: gated\nparams: {{gate: '{self.gate}'}}\n")
        site = write_plugin(tmp_path / "site", "gated_plugin", GATED_MODULE, "gated:GatedAgent")
        self.env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)]), "RAY_AUTH_MODE": "disabled"}
        self.command = CLI + ["--baselines-dir", str(baselines), "run", "suite", str(suite), "--agents", "gated"]
        self.command += ["--executor", executor, "--workers", "1", "--out", str(self.out)]
        self.procs: list[subprocess.Popen] = []

    def start_and_wait_mid_job(self) -> tuple[subprocess.Popen, list[int]]:
        """The run, once one job is written and the worker waits inside the next; the worker's pid."""
        proc = subprocess.Popen(
            self.command,
            cwd=ROOT,
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,  # a process group of its own, as a command started in a terminal
            preexec_fn=_terminal_signals,
        )
        self.procs.append(proc)
        deadline = time.monotonic() + STOP_GUARD_S
        while _complete_lines(self.out / "episodes.jsonl") < 1 or not self.pids("waiting"):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the run never got mid-job"
            time.sleep(0.05)
        assert self.pids("waiting") == self.pids("worker")
        return proc, self.pids("worker")

    def pids(self, kind: str) -> list[int]:
        return sorted(int(p.name.split("-")[1]) for p in self.gate.glob(f"{kind}-*"))

    def kill_leftovers(self) -> None:
        """After the test, pass or fail: whatever of this run still runs is killed (it ran the test's code)."""
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        for pid in self.pids("worker"):
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)

    def resume(self) -> subprocess.CompletedProcess:
        (self.gate / "open").touch()
        return subprocess.run(
            self.command, cwd=ROOT, env=self.env, capture_output=True, text=True, timeout=STOP_GUARD_S
        )


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting to be reaped does not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _terminal_signals() -> None:
    """In the child before exec: SIGINT as a terminal leaves it (default), whatever the test process inherited
    (a run keeps a SIGINT ignored at its start ignored, by design, as a background job of a script)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _signal_state(pid: int) -> str:
    """The blocked, ignored and caught signal masks of ``pid`` (hex, as /proc shows them)."""
    lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    return " ".join(line.replace("\t", "") for line in lines if line.startswith(("SigBlk", "SigIgn", "SigCgt")))


def _gone_within(pids: list[int], seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while any(map(_alive, pids)):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _stopped_in_one_line(run: GatedRun, send, code: int, word: str) -> None:
    """``send(proc)`` mid-job: exit ``code`` and one ``word:`` line, no traceback from any process, the
    workers gone, the finished line intact."""
    proc, workers = run.start_and_wait_mid_job()
    written = (run.out / "episodes.jsonl").read_bytes()
    dispositions = _signal_state(proc.pid)  # said on failure: was the signal blocked, ignored or caught?
    send(proc)
    _, stderr = proc.communicate(timeout=STOP_GUARD_S)
    assert proc.returncode == code, f"run's signal masks before the signal: {dispositions}\n{stderr}"
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert [x for x in stderr.splitlines() if x.startswith(f"{word}:")] == [
        f"{word}: {run.out} keeps 1 of {TINY_JOBS} jobs finished; run the same command again to resume"
    ]
    assert _gone_within(workers, 2.0)
    assert (run.out / "episodes.jsonl").read_bytes() == written and written.count(b"\n") == 1


def test_ctrl_c_mid_job_stops_in_one_line_and_a_rerun_resumes(gated):
    """What Ctrl-C in a terminal sends: SIGINT to the whole process group, workers included."""
    run = gated
    _stopped_in_one_line(run, lambda p: os.killpg(p.pid, signal.SIGINT), INTERRUPTED_EXIT, "interrupted")
    res = run.resume()
    assert res.returncode == 0, res.stderr
    assert f"{TINY_JOBS} jobs, 1 already finished, {TINY_JOBS - 1} ran, 0 failed" in res.stdout
    lines = ResultStore(run.out).lines()
    assert len(lines) == TINY_JOBS and len({x["job_id"] for x in lines}) == TINY_JOBS


@pytest.mark.parametrize(
    "send, code, word",
    [
        (lambda p: os.killpg(p.pid, signal.SIGINT), INTERRUPTED_EXIT, "interrupted"),
        (lambda p: p.send_signal(signal.SIGTERM), TERMINATED_EXIT, "terminated"),
    ],
    ids=["ctrl-c", "sigterm"],
)
def test_a_ray_run_stops_in_one_line(tmp_path, tiny_suite, send, code, word):
    """The Ray executor stops as the local one does (Ctrl-C, and SIGTERM, for which ``ray.init``
    installs a handler exiting 15 and Ray's ``wait`` re-raises a plain KeyboardInterrupt), its
    actor (the worker) gone too."""
    run = GatedRun(tmp_path, tiny_suite, executor="ray")
    try:
        _stopped_in_one_line(run, send, code, word)
    finally:
        run.kill_leftovers()


def test_sigterm_mid_job_stops_like_ctrl_c_with_exit_143(gated):
    """What ``kill PID`` sends: SIGTERM to the parent alone (resume is the Ctrl-C test's path)."""
    _stopped_in_one_line(gated, lambda p: p.send_signal(signal.SIGTERM), TERMINATED_EXIT, "terminated")


def test_a_worker_ends_within_2_s_of_its_parent_killed_mid_job(gated):
    """SIGKILL to the parent alone: no handler runs; the worker, inside a job that would wait a
    further ``WAIT_S`` and then wait for the next, must still end (no one is left to stop it)."""
    proc, workers = gated.start_and_wait_mid_job()
    proc.kill()
    proc.wait()  # not communicate(): a surviving worker would hold the pipes open
    assert len(workers) == 1 and _gone_within(workers, 2.0)


# ---------------------------------------------------------------- resuming into a run directory: episodes, code


def finished_tiny_run(out: Path, suite_path: Path) -> Path:
    """A run directory holding every oracle job of ``tiny_suite`` as finished (hand-made records,
    real job ids and config, as ``run suite`` writes them)."""
    from openin_bench.env.episodes import load_episodes
    from openin_bench.env.suite import load_suite
    from openin_bench.runner.jobs import make_jobs
    from openin_bench.runner.provenance import provenance
    from openin_bench.runner.run import _config, _line
    from openin_bench.runner.subset import Subset

    suite = load_suite(str(suite_path))
    store = ResultStore(out)
    meta = {"suite": suite.name, "suite_version": suite.version, "seed": 0, **provenance()}
    with store.writer() as w:
        for j in make_jobs(suite.name, suite.version, load_episodes(suite), [ORACLE], 0):
            w.append(_line(j, result(j, record(j.episode.id, [True]), privileged=True), meta))
        store.write_config(_config(store, store.read_config(), suite, [ORACLE], 0, "local", 1, None, Subset()))
    return out


def _edit_config(out: Path, change) -> None:
    config = json.loads((out / "config.json").read_text())
    change(config)
    (out / "config.json").write_text(json.dumps(config))


def test_a_run_dir_of_other_episodes_is_refused_and_fresh_sets_it_aside(tmp_path, tiny_suite):
    out = finished_tiny_run(tmp_path / "run", tiny_suite)
    assert json.loads((out / "config.json").read_text())["episodes"] == fingerprint(load_suite(str(tiny_suite)))
    _edit_config(out, lambda c: c["episodes"]["scenes"].update(scene_1="0" * 16))
    before = snapshot(out)
    command = ["run", "suite", str(tiny_suite), "--agents", "oracle", "--out", str(out)]
    res = CliRunner().invoke(app, command)
    assert res.exit_code == 2, res.output
    assert res.output.strip().splitlines() == [
        f"error: {out}: holds results on episodes made from another scene_1.json than {tiny_suite}'s; "
        "use another --out, or --fresh to set this one aside"
    ]
    assert snapshot(out) == before
    res = CliRunner().invoke(app, [*command, "--fresh", "--pictures", "0"])
    assert res.exit_code == 0, res.output
    aside = tmp_path / "run.old-1"
    assert f"{out}: the earlier run set aside as {aside}" in res.output
    assert f"{TINY_JOBS} jobs, 0 already finished, {TINY_JOBS} ran, 0 failed" in res.output
    assert snapshot(aside) == before  # set aside untouched, not deleted
    assert len(ResultStore(out).finished()) == TINY_JOBS


def test_resuming_a_run_of_other_code_names_both_commits_and_fresh(tmp_path, tiny_suite):
    """Job ids hash the suite, agent config, episode and seed, not the code: the finished jobs are kept."""
    from openin_bench.runner.provenance import git_sha

    out = finished_tiny_run(tmp_path / "run", tiny_suite)
    _edit_config(out, lambda c: c.update(git_sha="f" * 40))
    lines = (out / "episodes.jsonl").read_bytes()
    res = CliRunner().invoke(app, ["run", "suite", str(tiny_suite), "--agents", "oracle", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert f"{TINY_JOBS} jobs, {TINY_JOBS} already finished, 0 ran, 0 failed" in res.output
    (warning,) = [x for x in res.output.splitlines() if x.startswith("warning:")]
    assert warning == (
        f"warning: {out} holds {TINY_JOBS} finished jobs of git ffffffffffff, this is git {git_sha()[:12]}: they "
        "are kept, not rerun (a job id hashes the suite, agent config, episode and seed, not the code); --fresh "
        f"sets {out} aside as {out}.old-N and reruns everything"
    )
    assert (out / "episodes.jsonl").read_bytes() == lines
