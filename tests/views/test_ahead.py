"""Images written ahead of selection (vgact.views.ahead) over a real process pool: at most
``slots`` tasks run, none start after stop, a taken task gives its result or its error, and the
files of tasks not taken are removed."""

from __future__ import annotations

import multiprocessing
import time

import pytest

from vgact.views.ahead import Ahead


def _write(task):
    """An images task's shape: (index, dest, seconds); writes the four images of its index."""
    index, dest, seconds = task
    if seconds < 0:
        raise OSError(f"disk full writing {index}")
    time.sleep(seconds)
    for kind in ("rgb", "seg", "depth", "som"):
        (dest / f"{kind}_{index:03d}.png").write_bytes(b"png")
    return {"rgb": f"views/rgb_{index:03d}.png"}


class _Workers:
    """A process pool with the render pool's image_async."""

    def __init__(self, n: int):
        self.pool = multiprocessing.get_context("spawn").Pool(n)

    def image_async(self, task, done):
        return self.pool.apply_async(_write, (task,), callback=done, error_callback=done)


@pytest.fixture(scope="module")
def workers():
    w = _Workers(2)
    yield w
    w.pool.terminate()
    w.pool.join()


def test_runs_only_while_started_and_removes_what_is_not_taken(workers, tmp_path):
    ahead = Ahead(workers, 1)
    ahead.offer([(i, tmp_path, 0.05) for i in range(20)])
    assert ahead.started == 0  # offered, not started
    ahead.start()
    time.sleep(0.3)
    ahead.stop()
    started = ahead.started
    assert 1 <= started < 20  # one slot: one task at a time
    time.sleep(0.3)
    assert ahead.started == started  # the running task finished and started no other
    assert 0 in ahead and ahead.take(0) == {"rgb": "views/rgb_000.png"} and 0 not in ahead
    assert ahead.take(0) is None
    assert ahead.discard(tmp_path) == started - 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["depth_000.png", "rgb_000.png", "seg_000.png", "som_000.png"]


def test_slots_bound_the_tasks_in_flight_and_offer_replaces_the_queue(workers, tmp_path):
    ahead = Ahead(workers, 2)
    ahead.offer([(i, tmp_path, 1.0) for i in range(10)])
    ahead.start()
    time.sleep(0.2)
    assert ahead.started == 2  # two slots, each task still running
    ahead.offer([(0, tmp_path, 0.0), (7, tmp_path, 0.0)])  # 0 is running already: only 7 waits
    ahead.stop()
    ahead.start()
    assert ahead.started == 2  # both slots still busy
    ahead.discard(tmp_path)
    assert ahead.started == 2 and not list(tmp_path.iterdir())


def test_a_failed_task_raises_when_taken(workers, tmp_path):
    ahead = Ahead(workers, 1)
    ahead.offer([(3, tmp_path, -1.0), (4, tmp_path, 0.0)])
    ahead.start()
    with pytest.raises(OSError, match="disk full writing 3"):
        ahead.take(3)
    time.sleep(0.2)
    ahead.stop()
    assert ahead.take(4) == {"rgb": "views/rgb_004.png"}  # the failure freed its slot


def test_no_slots_start_nothing(workers, tmp_path):
    ahead = Ahead(workers, 0)
    ahead.offer([(1, tmp_path, 0.0)])
    ahead.start()
    assert ahead.started == 0 and 1 not in ahead and ahead.discard(tmp_path) == 0
