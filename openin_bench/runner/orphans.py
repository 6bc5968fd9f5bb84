"""Child processes that end when their parent does: no worker or sealed agent outlives its run.

On Linux the kernel sends the child SIGKILL the moment its parent dies (``prctl(PR_SET_PDEATHSIG)``),
even while the child is deep in native code (rendering) holding the GIL, so a killed run leaves
no worker finishing its job. Elsewhere a daemon thread waits on the parent's sentinel (a pipe
whose other end closes when the parent exits) and ends the process; it runs whenever the
interpreter lets a thread run (between bytecodes, or when native code releases the GIL).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import sys
import threading

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
ORPHAN_EXIT = 1  # exit code of a child that saw its parent gone


def exit_with_parent() -> None:
    """Call first thing in a ``multiprocessing`` child: it ends when its parent process does."""
    parent = mp.parent_process()
    if parent is None:
        return
    if not _parent_death_signal(signal.SIGKILL):
        threading.Thread(target=_exit_when_gone, args=(parent.sentinel,), name="orphan-watch", daemon=True).start()
    if os.getppid() != parent.pid:  # the parent died before the watch was set
        os._exit(ORPHAN_EXIT)


def _parent_death_signal(signum: int) -> bool:
    """Ask the kernel for ``signum`` at the parent's death; False where there is no prctl."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _exit_when_gone(sentinel: int) -> None:
    multiprocessing.connection.wait([sentinel])
    os._exit(ORPHAN_EXIT)
