"""Selected views' images written ahead, on a core the main process leaves idle.

While the main process searches bridge cameras and selects views (pure Python, one core), the
render workers would wait. Instead they render and write the images (lit RGB, seg, depth, SoM)
of the views the selection most likely keeps: the greedy cover of the candidates rendered so
far, in its order. An images task depends on its candidate alone (pose, marks, kept ids and
depth), so a view written ahead and then selected has exactly the bytes it would have had;
one written ahead and not selected has its files removed.

At most ``slots`` tasks are in flight (one per core the main process does not use), each next
one started from the pool's result thread only while the main process is busy, so that the
bridge candidates it sends wait for at most one images task per worker.
"""

from __future__ import annotations

import threading
from collections import deque
from pathlib import Path

IMAGE_KINDS = ("rgb", "seg", "depth", "som")


class Ahead:
    """Images tasks run ahead of selection, in a pool's spare workers."""

    def __init__(self, pool, slots: int):
        self.pool, self.slots = pool, max(0, slots)
        self._lock = threading.Lock()
        self._queue: deque = deque()
        self._results: dict[int, object] = {}
        self._active = False
        self._running = 0
        self.started = 0

    def offer(self, tasks: list[tuple]) -> None:
        """Replace the waiting tasks by ``tasks`` (images task tuples, most likely first); those
        started already are skipped."""
        with self._lock:
            self._queue = deque(t for t in tasks if t[0] not in self._results)

    def start(self) -> None:
        """Let tasks run (the main process is about to be busy on its own)."""
        with self._lock:
            self._active = True
            while self._running < self.slots and self._next():
                pass

    def stop(self) -> None:
        """Start no more tasks (those running finish)."""
        with self._lock:
            self._active = False

    def _next(self) -> bool:
        """Start the next waiting task (under the lock); False if none was started."""
        if not self._active or not self._queue:
            return False
        task = self._queue.popleft()
        self._running += 1
        self.started += 1
        self._results[task[0]] = self.pool.image_async(task, self._done)
        return True

    def _done(self, _result) -> None:
        with self._lock:
            self._running -= 1
            self._next()

    def __contains__(self, index: int) -> bool:
        """Whether candidate ``index``'s images were started ahead (and not taken yet)."""
        return index in self._results

    def take(self, index: int):
        """The images of candidate ``index`` if they were written ahead (waits for a running
        task; raises its error), else None."""
        result = self._results.pop(index, None)
        return None if result is None else result.get()

    def discard(self, dest: Path) -> int:
        """Wait for the tasks not taken and remove the files they wrote into ``dest``; how many."""
        self.stop()
        left = sorted(self._results)
        for index in left:
            self._results.pop(index).wait()
            for kind in IMAGE_KINDS:
                (dest / f"{kind}_{index:03d}.png").unlink(missing_ok=True)
        return len(left)
