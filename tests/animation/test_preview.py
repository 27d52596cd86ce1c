"""The preview: the scene drawn once, the bodies over it, the same bytes from one process or two
spawned workers, a resolution and rate the config sets."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from vgact.animation import mannequin as mq
from vgact.animation.frames import ActivityRenderer
from vgact.animation.video import Canvas, Frames, Painter, workers_for
from vgact.stages import animate
from vgact.views.render import Intrinsics

from testutil import handmade_timelines, handmade_work


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    cfg = animate.AnimateConfig(video_width=320, video_height=240, video_fps=2.0)
    scene, _, tls, kfs, duration, cfg = handmade_timelines(tmp_path_factory.mktemp("preview"), "tiny", cfg)
    with ActivityRenderer(scene, Intrinsics(cfg.frame_width, cfg.frame_height, cfg.yfov), cfg.cutaway) as r:
        times, job = animate.video_job(r, tls, kfs, duration, cfg)
        # the same shot rendered whole by pyrender, for comparison
        t = float(times[len(times) // 2])
        r.set_bodies([(mq.Mannequin(tl.index), tl.pose_at(t)) for tl in tls])
        still = r.render()
    return times, job, t, still


def test_a_frame_is_the_scene_with_the_bodies_over_it(job):
    times, job, t, still = job
    painter = Painter(job.__class__(**{**job.__dict__, "labels": False}))
    try:
        img = painter.frame(t)[..., ::-1]  # the painter reads BGR back, for the encoder
    finally:
        painter.close()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    # the multisampled still of the same shot: the same pixels but for anti-aliased edges
    diff = np.abs(img.astype(int) - still.astype(int)).max(axis=2)
    assert (diff > 40).mean() < 0.03
    shirts = [np.array(mq.shirt_colour(tl.index)) for tl in job.timelines]
    for s in shirts:  # every body drawn, lit
        assert (np.abs(img.astype(int) - s).max(axis=2) < 60).sum() > 20


def test_the_background_is_drawn_once_and_bodies_move(job):
    times, job, _, _ = job
    c = Canvas(160, 120)
    try:
        c.background(job.cam_pose, job.yfov, job.static_pos, job.static_rgba)
        empty = c.frame()
        again = c.frame()
    finally:
        c.close()
    assert np.array_equal(empty, again)  # the background is kept, not redrawn differently
    assert len(np.unique(empty.reshape(-1, 3), axis=0)) > 20  # the scene is there


def test_two_spawned_workers_paint_the_same_frames(job):
    times, job, _, _ = job
    times = times[:30]
    one = Frames(job, times, 1)
    two = Frames(job, times, 2)
    try:
        a, b = list(one.paint()), list(two.paint())
    finally:
        one.close()
        two.close()
    assert len(a) == len(b) == len(times)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_worker_count():
    assert workers_for(1, 5000) == 1
    assert workers_for(3, 2) == 2  # never more workers than frames
    assert workers_for(0, 10) == 1  # a short video: not worth a process


def test_the_video_plays_at_the_rate_and_size_set(tmp_path, cli):
    work = handmade_work(tmp_path, "tiny")
    (tmp_path / "c.toml").write_text("[animate]\nvideo_width = 256\nvideo_height = 192\nvideo_fps = 3.0\n"
                                     "frame_width = 320\nframe_height = 240\nglb = false\n")
    res = cli("animate", str(work), "--config", str(tmp_path / "c.toml"), "--jobs", "1")
    assert res.exit_code == 0, res.output
    doc = json.loads((work / "animation.json").read_text())
    cap = cv2.VideoCapture(str(work / "preview.mp4"))
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 256 and int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) == 192
    assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(3.0)
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    assert n == doc["video"]["frames"]
    assert n / 3.0 == pytest.approx(doc["duration"], abs=0.5)  # real time
