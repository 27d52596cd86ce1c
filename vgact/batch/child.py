"""``python -m vgact.batch.child run SCENE -o WORK ...``: `vgact run` for one scene of a batch.

The same command line as `vgact run`, in a process that dies with the one that started it
(Linux ``PR_SET_PDEATHSIG``): when a batch, a pool thread or a Ray worker is killed, its scene
stops too instead of writing on in the background while a restarted batch runs that scene again.
Set here rather than in a ``preexec_fn``, which is not safe in the batch's threaded pool.
"""

from __future__ import annotations

import os
import signal
import sys

from .attempt import PARENT_ENV


def die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent exits (Linux; elsewhere nothing)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return  # no prctl: the scene just outlives a killed batch, as any subprocess would
    parent = os.environ.get(PARENT_ENV)
    if parent and parent.isdigit() and os.getppid() != int(parent):
        os._exit(137)  # the parent died before prctl took effect: nobody waits for this scene


def main() -> None:
    """Run the vgact command line on this process's arguments."""
    die_with_parent()
    from ..cli import app

    app(prog_name="vgact")


if __name__ == "__main__":
    main()
