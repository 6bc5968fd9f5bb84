"""How a run is stopped from outside: Ctrl-C (SIGINT) and SIGTERM both raise ``KeyboardInterrupt`` in
the main thread, never while a result line is being written; ``Stoppable.received`` says which.

SIGTERM is what ``kill``, ``timeout`` and service managers send; treating it as Ctrl-C means the
workers are stopped and the run says how to resume, instead of the parent dying with its workers
left behind. A SIGINT that was ignored when the run started (a background job of a script) stays
ignored.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class Stoppable:
    """Installs the handlers while it is entered (main thread only; elsewhere signals stay as they are).
    ``received`` is the last signal handled, the one place that says which: an exception type could
    not (Ray's ``wait`` turns any ``KeyboardInterrupt`` raised inside it into a new plain one)."""

    def __init__(self):
        self._held = False
        self._pending = False  # a signal arrived while held
        self._previous: dict[int, object] = {}
        self.received: int | None = None

    def __enter__(self) -> Stoppable:
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                if signum == signal.SIGINT and signal.getsignal(signum) is not signal.default_int_handler:
                    continue  # ignored (or handled) by whoever started us
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    @contextmanager
    def held(self) -> Iterator[None]:
        """A signal arriving inside takes effect on leaving it."""
        self._held = True
        try:
            yield
        finally:
            self._held = False
            if self._pending:
                self._pending = False
                raise KeyboardInterrupt

    def _handle(self, signum, frame) -> None:
        self.received = signum
        if self._held:
            self._pending = True
        else:
            raise KeyboardInterrupt


@contextmanager
def handlers_kept() -> Iterator[None]:
    """SIGINT and SIGTERM handle as before once the block ends, whatever it installed (``ray.init``
    installs a SIGTERM handler that exits with 15, which would bypass ``Stoppable``); main thread only."""
    before = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for signum, handler in before.items():
            signal.signal(signum, handler)
