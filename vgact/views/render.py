"""Offscreen rendering of a scene with pyrender: lit RGB, instance ids and depth.

Instance ids come from pyrender's SEG pass (flat colours, no multisampling), which matches ray
casting; the RGB pass is multisampled and only for looking at. In seg images a pixel holds
``object id + 1`` (0 = no object: background, walls, floor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import trimesh

from ..errors import RenderError
from ..gl import pyrender
from ..scene import Scene
from ..shapes import category_colour  # noqa: F401  (re-exported: frames and gltf colour by it)

STRUCTURE_CODE = 0xFFFF  # seg value of walls and floors while rendering; written out as 0
STRUCTURE_COLOURS = {"wall": (225, 220, 210, 255), "floor": (170, 150, 125, 255), "window": (170, 200, 225, 255)}


def look_pose(position, yaw: float, pitch: float) -> np.ndarray:
    """Camera-to-world pose (OpenGL axes: looks along -z, +y up) at ``position``, heading ``yaw``."""
    f = np.array([math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)])
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = r, u, -f, position
    return pose


@dataclass(frozen=True)
class Intrinsics:
    width: int
    height: int
    yfov: float

    @property
    def fy(self) -> float:
        return (self.height / 2) / math.tan(self.yfov / 2)

    @property
    def fx(self) -> float:
        return self.fy  # square pixels: pyrender sets the aspect ratio from the viewport

    @property
    def cx(self) -> float:
        return self.width / 2

    @property
    def cy(self) -> float:
        return self.height / 2

    def to_json(self) -> dict:
        return {"fx": round(self.fx, 4), "fy": round(self.fy, 4), "cx": self.cx, "cy": self.cy}

    def project(self, pose: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (N, 3) to pixels (N, 2) [u right, v down] and depths (N,) along the view."""
        rel = (np.asarray(pts, float) - pose[:3, 3]) @ pose[:3, :3]
        depth = -rel[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.cx + self.fx * rel[:, 0] / depth
            v = self.cy - self.fy * rel[:, 1] / depth
        return np.c_[u, v], depth

    def ray_scale(self) -> np.ndarray:
        """Per pixel, Euclidean distance per unit of depth (to turn z-depth into range)."""
        u = (np.arange(self.width) + 0.5 - self.cx) / self.fx
        v = (np.arange(self.height) + 0.5 - self.cy) / self.fy
        return np.sqrt(1 + u[None, :] ** 2 + v[:, None] ** 2)


def _coloured(mesh: trimesh.Trimesh, category: str | None, kind: str | None) -> trimesh.Trimesh:
    if mesh.visual.kind is None or (mesh.visual.kind == "vertex" and np.all(mesh.visual.vertex_colors[:, :3] == 102)):
        mesh = mesh.copy()
        colour = STRUCTURE_COLOURS.get(kind, (200, 200, 200, 255)) if category is None else category_colour(category)
        mesh.visual.face_colors = colour
    return mesh


class SceneRenderer:
    """One pyrender scene and offscreen context; render RGB or ids+depth from any camera pose."""

    def __init__(self, scene: Scene, intr: Intrinsics, include_ceiling: bool = False, extra: list | None = None):
        self.intr = intr
        self.pr = pyrender.Scene(ambient_light=np.array([0.38, 0.38, 0.38]), bg_color=np.array([0.93, 0.94, 0.96, 1.0]))
        self.seg_map = {}
        self.object_nodes = []  # (node, bounding-sphere centre, radius) for frustum culling
        for o in scene.objects:
            if o.id + 1 >= STRUCTURE_CODE:
                raise RenderError(f"{o.name}: ids must be below {STRUCTURE_CODE - 1} to fit 16-bit instance images — renumber the objects")
            mesh = scene.object_mesh(o)
            node = self._add(mesh, o.id + 1, o.name, category=o.category)
            lo, hi = mesh.bounds
            self.object_nodes.append((node, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)))
        # Structure shares one seg code, so it goes in as one node per kind: far fewer draw calls
        # (pyrender's per-primitive Python overhead dominates a render of a furnished scene).
        by_kind: dict[str, list] = {}
        for s in scene.structure:
            if s.kind in ("door",) or (s.kind == "ceiling" and not include_ceiling):
                continue  # doors are open passages; ceilings would hide the room from above
            mesh = scene.structure_mesh(s)
            if not np.isfinite(mesh.vertices).all():
                raise RenderError(f"{s.kind} {s.id or ''}: mesh has non-finite vertices — fix or re-export it")
            by_kind.setdefault(s.kind, []).append(_coloured(mesh, None, s.kind))
        for kind, meshes in sorted(by_kind.items()):
            self._add(trimesh.util.concatenate(meshes), STRUCTURE_CODE, kind, kind=kind)
        for mesh, code in extra or []:
            self._add(mesh, code, "extra")
        self.camera = self.pr.add(pyrender.PerspectiveCamera(yfov=intr.yfov, znear=0.05, zfar=60.0))
        self.key = self.pr.add(pyrender.DirectionalLight(color=np.ones(3), intensity=2.6))
        self.fill = self.pr.add(pyrender.DirectionalLight(color=np.ones(3), intensity=1.2),
                                pose=look_pose([0, 0, 0], 0.7, -1.2))
        try:
            self.renderer = pyrender.OffscreenRenderer(intr.width, intr.height)
        except Exception as e:
            raise RenderError(
                f"cannot open an offscreen GL context ({' '.join(str(e).split())[:100]}) — install libosmesa6 "
                "(make setup) and keep PYOPENGL_PLATFORM=osmesa, or set it to egl on a GPU machine") from None

    def _add(self, mesh: trimesh.Trimesh, code: int, label: str, category: str | None = None, kind: str | None = None):
        if not np.isfinite(mesh.vertices).all():
            raise RenderError(f"{label}: mesh has non-finite vertices and cannot be rendered — fix or re-export the mesh")
        try:
            node = self.pr.add(pyrender.Mesh.from_trimesh(_coloured(mesh, category, kind), smooth=False))
        except Exception as e:
            raise RenderError(f"{label}: mesh cannot be rendered ({' '.join(str(e).split())[:100]}) — re-export it") from None
        self.seg_map[node] = np.array([code & 0xFF, (code >> 8) & 0xFF, 0], np.uint8)
        return node

    def _cull(self, pose: np.ndarray, beyond: float | None) -> None:
        """Hide objects whose bounding sphere lies outside the view frustum (or beyond a range).

        Culled objects cannot put a pixel in the image, so ids and depth are unchanged; it only
        saves pyrender's per-primitive draw overhead.
        """
        if not self.object_nodes:
            return
        centres = np.array([c for _, c, _ in self.object_nodes])
        radii = np.array([r for _, _, r in self.object_nodes])
        rel = (centres - pose[:3, 3]) @ pose[:3, :3]  # camera frame: looks along -z
        z = -rel[:, 2]
        tx = math.tan(self.intr.yfov / 2) * self.intr.width / self.intr.height
        ty = math.tan(self.intr.yfov / 2)
        nx_, ny_ = 1 / math.sqrt(1 + tx * tx), 1 / math.sqrt(1 + ty * ty)
        visible = z > -radii
        visible &= (np.abs(rel[:, 0]) - tx * z) * nx_ < radii
        visible &= (np.abs(rel[:, 1]) - ty * z) * ny_ < radii
        if beyond is not None:
            visible &= np.linalg.norm(rel, axis=1) - radii <= beyond
        for (node, _, _), v in zip(self.object_nodes, visible):
            node.mesh.is_visible = bool(v)

    def _show_all(self) -> None:
        for node, _, _ in self.object_nodes:
            node.mesh.is_visible = True

    def _place(self, pose: np.ndarray) -> None:
        self.pr.set_pose(self.camera, pose)
        # key light shines along the view, tilted down, so faces turned to the viewer are lit
        tilt = look_pose([0, 0, 0], math.atan2(-pose[1, 2], -pose[0, 2]), -0.6)
        self.pr.set_pose(self.key, tilt)

    def render_ids(self, pose: np.ndarray, cull_beyond: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Instance ids (H, W) uint16 (object id + 1; 0 none) and z-depth (H, W) in metres (0 = empty).

        ``cull_beyond`` leaves out objects wholly farther than that many metres (they cannot
        hide anything nearer, so the marks of nearer objects are unchanged).
        """
        self._place(pose)
        self._cull(pose, cull_beyond)
        try:
            colour, depth = self.renderer.render(self.pr, flags=pyrender.RenderFlags.SEG, seg_node_map=self.seg_map)
        finally:
            self._show_all()
        ids = colour[..., 0].astype(np.uint16) | (colour[..., 1].astype(np.uint16) << 8)
        ids[ids == STRUCTURE_CODE] = 0
        return ids, depth

    def render_rgb(self, pose: np.ndarray) -> np.ndarray:
        """A lit colour image (H, W, 3) uint8."""
        self._place(pose)
        self._cull(pose, None)
        try:
            colour, _ = self.renderer.render(self.pr)
        finally:
            self._show_all()
        return np.ascontiguousarray(colour[..., :3])

    def close(self) -> None:
        self.renderer.delete()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
