"""The preview's frames: a fixed camera, the scene drawn once, only the bodies drawn per frame.

One camera and one set of cut walls serve the whole video, so the scene's picture and depth
are the same in every frame. A :class:`Canvas` draws them once into a background framebuffer;
each frame copies that background (colour and depth) and draws the posed bodies over it with
one vertex buffer rewritten in place, then reads the pixels back. On llvmpipe that costs a
fraction of rendering the whole scene per frame.

Frames can be painted by worker processes (``jobs``): each is SPAWNED (a fresh interpreter,
never a fork: Mesa's llvmpipe threads do not survive one) and opens its own GL context. A
frame depends only on its time and the job, and every worker runs the same code on the same GL
driver, so the video's bytes do not depend on the number of workers.
"""

from __future__ import annotations

import ctypes
import math
import os
from dataclasses import dataclass

import numpy as np

from .. import workers as worker_objects
from . import mannequin as mq
from .frames import Labels, label_marks, shade

BACKGROUND = (0.93, 0.94, 0.96, 1.0)  # as the keyframe stills
MIN_FRAMES_PER_WORKER = 400  # frames below which a spawned worker costs more to start than it saves
CHUNK = 24  # frames per task handed to a worker

VERTEX = """#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 colour;
uniform mat4 mvp;
out vec4 c;
void main() { c = colour; gl_Position = mvp * vec4(position, 1.0); }
"""
FRAGMENT = """#version 330 core
in vec4 c;
out vec4 frag;
void main() { frag = clamp(c, 0.0, 1.0); }
"""


def projection(yfov: float, width: int, height: int, znear: float = 0.05, zfar: float = 80.0) -> np.ndarray:
    """The OpenGL perspective matrix of the keyframes' camera (pyrender's PerspectiveCamera)."""
    t = math.tan(yfov / 2)
    p = np.zeros((4, 4))
    p[0, 0] = 1.0 / (width / height * t)
    p[1, 1] = 1.0 / t
    p[2, 2] = (zfar + znear) / (znear - zfar)
    p[2, 3] = 2 * zfar * znear / (znear - zfar)
    p[3, 2] = -1.0
    return p


class Canvas:
    """A GL context with a background framebuffer (the scene) and a frame buffer (scene + bodies)."""

    def __init__(self, width: int, height: int):
        from ..errors import RenderError
        from ..gl import pyrender

        self.width, self.height = width, height
        try:  # pyrender opens the context on the platform vgact uses (OSMesa or EGL)
            self._offscreen = pyrender.OffscreenRenderer(width, height)
        except Exception as e:
            raise RenderError(f"cannot open an offscreen GL context ({' '.join(str(e).split())[:100]}) — "
                              "install libosmesa6 (make setup) and keep PYOPENGL_PLATFORM=osmesa") from None
        from OpenGL import GL
        from OpenGL.GL import shaders

        self.gl = GL
        global _read_pixels
        from OpenGL.raw.GL.VERSION.GL_1_0 import glReadPixels as _read_pixels
        self._current()
        self.program = shaders.compileProgram(shaders.compileShader(VERTEX, GL.GL_VERTEX_SHADER),
                                              shaders.compileShader(FRAGMENT, GL.GL_FRAGMENT_SHADER))
        self._mvp = GL.glGetUniformLocation(self.program, "mvp")
        self.back, self.front = self._framebuffer(), self._framebuffer()
        self._static = self._buffers()
        self._bodies = self._buffers()
        self._sizes = {self._static[1]: 0, self._bodies[1]: 0}
        self.mvp = np.eye(4, dtype=np.float32)
        self._pixels = np.empty((height, width, 4), np.uint8)

    def _current(self) -> None:
        self._offscreen._platform.make_current()

    def _framebuffer(self) -> int:
        GL = self.gl
        fb = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fb)
        for fmt, at in ((GL.GL_RGBA8, GL.GL_COLOR_ATTACHMENT0), (GL.GL_DEPTH_COMPONENT24, GL.GL_DEPTH_ATTACHMENT)):
            rb = GL.glGenRenderbuffers(1)
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
            GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, fmt, self.width, self.height)
            GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, at, GL.GL_RENDERBUFFER, rb)
        return fb

    def _buffers(self) -> tuple[int, int]:
        GL = self.gl
        vao, vbo = GL.glGenVertexArrays(1), GL.glGenBuffers(1)
        GL.glBindVertexArray(vao)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 3, GL.GL_FLOAT, GL.GL_FALSE, 28, GL.ctypes.c_void_p(0))
        GL.glEnableVertexAttribArray(1)
        GL.glVertexAttribPointer(1, 4, GL.GL_FLOAT, GL.GL_FALSE, 28, GL.ctypes.c_void_p(12))
        GL.glBindVertexArray(0)
        return vao, vbo

    def _upload(self, vbo: int, pos: np.ndarray, rgba: np.ndarray) -> int:
        """Interleave and upload; the buffer is reallocated only when it must grow."""
        GL = self.gl
        data = np.empty((len(pos), 7), np.float32)
        data[:, :3], data[:, 3:] = pos, rgba
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        if data.nbytes > self._sizes[vbo]:
            GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_DYNAMIC_DRAW)
            self._sizes[vbo] = data.nbytes
        elif data.nbytes:
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, data.nbytes, data)
        return len(pos)

    def _draw(self, buffers: tuple[int, int], count: int) -> None:
        GL = self.gl
        if not count:
            return
        GL.glUseProgram(self.program)
        GL.glUniformMatrix4fv(self._mvp, 1, GL.GL_TRUE, self.mvp)
        GL.glBindVertexArray(buffers[0])
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, count)
        GL.glBindVertexArray(0)

    def background(self, cam_pose: np.ndarray, yfov: float, pos: np.ndarray, rgba: np.ndarray) -> None:
        """Aim the camera (OpenGL camera-to-world pose) and draw the scene's triangles once."""
        GL = self.gl
        self._current()
        self.mvp = (projection(yfov, self.width, self.height) @ np.linalg.inv(cam_pose)).astype(np.float32)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.back)
        GL.glViewport(0, 0, self.width, self.height)
        GL.glClearColor(*BACKGROUND)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glEnable(GL.GL_CULL_FACE)  # as pyrender draws single-sided meshes
        GL.glCullFace(GL.GL_BACK)
        self._draw(self._static, self._upload(self._static[1], pos, rgba))

    def frame(self, pos: np.ndarray, rgba: np.ndarray) -> np.ndarray:
        """The background with these triangles drawn over it, as an (H, W, 3) uint8 picture."""
        GL = self.gl
        self._current()
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self.back)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self.front)
        w, h = self.width, self.height
        GL.glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.front)
        self._draw(self._bodies, self._upload(self._bodies[1], pos, rgba))
        # straight into a kept buffer (PyOpenGL's own glReadPixels allocates and converts each time)
        _read_pixels(0, 0, w, h, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, self._pixels.ctypes.data_as(ctypes.c_void_p))
        return np.ascontiguousarray(self._pixels[::-1, :, :3])

    def close(self) -> None:
        """Release the GL context."""
        if self._offscreen is not None:
            self._offscreen.delete()
            self._offscreen = None


@dataclass
class VideoJob:
    """Everything a worker needs to paint any frame: the camera, the lit scene, the timelines."""

    width: int
    height: int
    yfov: float
    cam_pose: np.ndarray
    key: np.ndarray  # the key light's direction (baked into the bodies' colours)
    static_pos: np.ndarray  # the scene's triangles for this shot, (3F, 3) float32
    static_rgba: np.ndarray  # and their lit colours, (3F, 4) float32
    timelines: list
    keyframes: list[dict]
    labels: bool
    crowd: int


class Painter:
    """Draws the frame at time ``t``: poses every body, draws it over the scene, labels it."""

    def __init__(self, job: VideoJob):
        self.job = job
        self.canvas = Canvas(job.width, job.height)
        self.canvas.background(job.cam_pose, job.yfov, job.static_pos, job.static_rgba)
        self.mannequins = [mq.Mannequin(tl.index) for tl in job.timelines]
        self.kf_times = [k["time"] for k in job.keyframes]
        self.kf_index = [k["index"] for k in job.keyframes]
        self.labels = Labels()
        from ..views.render import Intrinsics

        self.intr = Intrinsics(job.width, job.height, job.yfov)

    def frame(self, t: float) -> np.ndarray:
        job = self.job
        segs = [tl.segment_at(t) for tl in job.timelines]
        poses = [seg.pose_at(t) for seg in segs]
        tf = mq.world_transforms_many(poses)
        tris, colours = mq.posed_triangles(list(zip(self.mannequins, poses)), tf)
        img = self.canvas.frame(*shade(tris, colours, job.key))
        if job.labels:
            k = max(i for i, kt in enumerate(self.kf_times) if kt <= t + 1e-9)
            marks = label_marks(job.timelines, self.mannequins, tf, [s.clip for s in segs], job.crowd,
                                hidden=[p.hidden for p in poses])
            img = self.labels.draw(img, self.intr, job.cam_pose, marks,
                                   caption=f"t = {t:5.1f} s   keyframe {self.kf_index[k]}", copy=False)
        return img

    def close(self) -> None:
        self.canvas.close()


def workers_for(jobs: int, frames: int) -> int:
    """Worker processes for ``frames`` frames: ``jobs`` when set (1: none, paint here), else one per
    core, at most one per MIN_FRAMES_PER_WORKER frames (1 below that: paint here)."""
    if jobs > 0:
        return max(1, min(jobs, frames))
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(cores, frames // MIN_FRAMES_PER_WORKER))


_read_pixels = None


def _paint(times: list[float]) -> list[np.ndarray]:
    return [worker_objects.this().frame(t) for t in times]


class Frames:
    """The video's frames in order, painted here (one worker) or by spawned workers.

    Start it early: the workers import vgact and open their GL contexts while this process
    does other work (the keyframe stills); :meth:`paint` then yields the frames in order.
    """

    def __init__(self, job: VideoJob, times: np.ndarray, workers: int):
        self.job, self.times, self.workers = job, [float(t) for t in times], workers
        self.pool = None
        if workers > 1:
            import multiprocessing

            self.pool = multiprocessing.get_context("spawn").Pool(workers, initializer=worker_objects.init,
                                                                    initargs=(Painter, job))

    def paint(self):
        """Yield every frame, in time order."""
        chunks = [self.times[i:i + CHUNK] for i in range(0, len(self.times), CHUNK)]
        if self.pool is None:
            painter = Painter(self.job)
            try:
                for c in chunks:
                    yield from (painter.frame(t) for t in c)
            finally:
                painter.close()
            return
        for imgs in self.pool.imap(_paint, chunks):
            yield from imgs

    def close(self, ok: bool = True) -> None:
        """Let the workers exit (or stop them, after an error)."""
        if self.pool is not None:
            if ok:
                self.pool.close()
            else:
                self.pool.terminate()
            self.pool.join()
            self.pool = None
