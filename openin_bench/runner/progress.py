"""Live progress of a run (rich): jobs done / total, episodes per minute, ETA, failures; one line per
job where the output is not a terminal."""

from __future__ import annotations

import time

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn


class RunProgress:
    def __init__(self, title: str, total: int, done: int, console: Console):
        self.console = console
        self.progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]} ep/min  ETA {task.fields[eta]}  [red]{task.fields[failed]} failed"),
            console=console,
            transient=False,
        )
        self.task = self.progress.add_task(title, total=total, completed=done, rate="-", eta="-", failed=0)
        self.total, self.done, self.new, self.failed = total, done, 0, 0
        self.t0 = time.perf_counter()

    def __enter__(self) -> "RunProgress":
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()

    def advance(self, label: str, failed: bool, note: str = "") -> None:
        self.done, self.new, self.failed = self.done + 1, self.new + 1, self.failed + failed
        per_min = self.new / max(time.perf_counter() - self.t0, 1e-9) * 60
        eta = time.strftime("%H:%M:%S", time.gmtime((self.total - self.done) / per_min * 60 if per_min > 0 else 0))
        self.progress.update(self.task, completed=self.done, rate=f"{per_min:.1f}", failed=self.failed, eta=eta)
        if failed:
            self.console.print(f"[red]failed[/red] {label}: {note}")
        elif not self.console.is_terminal:  # a log (CI): the bar only renders at the end there
            self.console.print(
                f"{self.done}/{self.total} {label} ({per_min:.1f} ep/min, ETA {eta}, {self.failed} failed)"
            )
