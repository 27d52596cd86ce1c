"""The preview's frames: every character posed at a time, labelled, rendered.

One camera and one set of cut walls serve the whole video, so a frame depends only on its
time. Frames are rendered in this one process: workers forked from it hang in Mesa's
llvmpipe (its rasteriser threads do not survive a fork); spawned workers, each importing vgact
and loading the scene again, are not used.
"""

from __future__ import annotations

import numpy as np

from .frames import Labels


class Painter:
    """Draws the frame at time ``t``: poses every body in place, renders, labels."""

    def __init__(self, timelines, mannequins, keyframes, cam_pose, labels: bool, label_fn):
        self.timelines, self.mannequins = timelines, mannequins
        self.kf_times = [k["time"] for k in keyframes]
        self.kf_index = [k["index"] for k in keyframes]
        self.cam_pose, self.labels_on, self.label_fn = cam_pose, labels, label_fn
        self.labels = Labels()

    def frame(self, r, t: float) -> np.ndarray:
        segs = [tl.segment_at(t) for tl in self.timelines]
        poses = [seg.pose_at(t) for seg in segs]
        r.pose_bodies(list(zip(self.mannequins, poses)))  # in place: one vertex buffer, rewritten
        img = r.render()
        if self.labels_on:
            k = max(i for i, kt in enumerate(self.kf_times) if kt <= t + 1e-9)
            img = self.labels.draw(img, r.intr, self.cam_pose,
                                   self.label_fn(self.timelines, self.mannequins, poses, [s.clip for s in segs]),
                                   caption=f"t = {t:5.1f} s   keyframe {self.kf_index[k]}")
        return img


def frames(r, painter: Painter, times: np.ndarray):
    """The frames at ``times``, in order."""
    for t in times:
        yield painter.frame(r, float(t))
