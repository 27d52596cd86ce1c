"""Pictures of an activity: the scene with posed mannequins, from a camera that shows them.

One :class:`ActivityRenderer` (one pyrender scene, one offscreen context per picture size)
renders the keyframe stills and every video frame: the scene's objects and structure coloured
as :class:`vgact.views.render.SceneRenderer` colours them, with every wall and window in two versions,
full height and a stub cut at ``cutaway`` metres. A wall that stands between the camera and a
character is drawn as its stub (the cutaway view of architectural drawings), and so is every wall in the picture that
begins nearer the camera than the nearest character: characters are never hidden behind walls,
and the walls behind them still frame the rooms.

The camera is an elevated three-quarter view: from each of 16 headings, it is placed at the
nearest distance from which every character (feet to head) fits in the frame with a margin; the
heading that sees most faces, with the fewest characters behind tall furniture, wins.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import trimesh

from ..gl import pyrender
from ..errors import RenderError
from ..views.render import STRUCTURE_COLOURS, Intrinsics, category_colour, look_pose
from ..scene import Box, Scene
from . import mannequin as mq

CUT_KINDS = ("wall", "window")


def _segment_hits_box(p0: np.ndarray, p1: np.ndarray, box: Box, grow: float = 0.0) -> np.ndarray:
    """For segments p0[i]-p1[i] (N, 3), whether each passes through the oriented ``box``."""
    t = box.transform()
    inv_r = t[:3, :3].T
    a = (p0 - t[:3, 3]) @ inv_r.T
    b = (p1 - t[:3, 3]) @ inv_r.T
    half = np.asarray(box.size) / 2 + grow
    d = b - a
    lo = np.zeros(len(a))
    hi = np.ones(len(a))
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(3):
            inv = 1.0 / d[:, k]
            t0 = (-half[k] - a[:, k]) * inv
            t1 = (half[k] - a[:, k]) * inv
            near = np.where(np.isfinite(inv), np.minimum(t0, t1), np.where(np.abs(a[:, k]) <= half[k], -np.inf, np.inf))
            far = np.where(np.isfinite(inv), np.maximum(t0, t1), np.where(np.abs(a[:, k]) <= half[k], np.inf, -np.inf))
            lo = np.maximum(lo, near)
            hi = np.minimum(hi, far)
    return lo <= hi


def _wall_stub(s, mesh: trimesh.Trimesh, height: float) -> trimesh.Trimesh | None:
    if s.box is not None and s.mesh is None:
        b = s.box
        top = min(b.top, height)
        if top - b.bottom <= 1e-3:
            return None
        stub = Box((b.center[0], b.center[1], (b.bottom + top) / 2), (b.size[0], b.size[1], top - b.bottom), b.yaw)
        return stub.trimesh()
    # A mesh wall (a scan's, a glTF house's) is cut by dropping what lies wholly above the cut
    # and flattening what crosses it onto the cut height: trimesh's plane slicing needs shapely,
    # which vgact does not depend on, and a stub only has to show where the wall runs.
    v = np.asarray(mesh.vertices, float)
    f = np.asarray(mesh.faces)
    keep = f[(v[f, 2] < height).any(axis=1)]
    cut = None
    if len(keep):
        cut = trimesh.Trimesh(np.c_[v[:, :2], np.minimum(v[:, 2], height)], keep, process=False)
        if mesh.visual.kind == "vertex":
            cut.visual.vertex_colors = np.asarray(mesh.visual.vertex_colors)
    return cut if cut is not None and len(cut.faces) else None


def body_points(pose: mq.Pose) -> np.ndarray:
    """Feet, pelvis and head top of a posed mannequin (world), for framing and occlusion tests."""
    tf = pose.world_transforms()
    head = tf["head"] @ np.array([0.0, 0.0, 0.26, 1.0])
    feet = [tf[k] @ np.array([0.0, 0.0, -mq.SOLE, 1.0]) for k in ("foot_l", "foot_r")]
    return np.array([head[:3], tf["hips"][:3, 3], feet[0][:3], feet[1][:3]])


@dataclasses.dataclass(frozen=True)
class Shot:
    pose: np.ndarray
    heading: float
    distance: float


def frame_shot(points: np.ndarray, facings: np.ndarray, intr: Intrinsics, pitch: float, margin: float = 0.1,
               min_distance: float = 4.5, occluders: list[Box] = (), look_at: np.ndarray | None = None) -> Shot:
    """An elevated view that fits ``points`` (N, 3) in the frame, chosen among 16 headings.

    ``facings`` (M,) are the characters' body headings and ``look_at`` (M, 3) their chests: a
    heading scores by how well it sees the characters from the front three-quarters (best about
    45 degrees off a character's facing, where both the face and the pose read) and loses for
    each character hidden behind an ``occluder``.
    """
    pts = np.asarray(points, float)
    lo, hi = pts.min(0), pts.max(0)
    centre0 = (lo + hi) / 2
    tx = math.tan(intr.yfov / 2) * intr.width / intr.height * (1 - margin)
    ty = math.tan(intr.yfov / 2) * (1 - margin)
    cands = []
    for k in range(16):
        heading = -3 * math.pi / 4 + k * math.pi / 8  # from the south-west first: ties keep it
        pose = look_pose([0, 0, 0], heading, pitch)
        r, u, f = pose[:3, 0], pose[:3, 1], -pose[:3, 2]
        rel = pts - centre0
        x, y = rel @ r, rel @ u
        centre = centre0 + r * (x.max() + x.min()) / 2 + u * (y.max() + y.min()) / 2
        for _ in range(3):  # nearest distance that fits, then re-centre in perspective
            rel = pts - centre
            x, y, z = rel @ r, rel @ u, rel @ f
            d = max(float(np.max(np.abs(x) / tx - z)), float(np.max(np.abs(y) / ty - z)), min_distance)
            px, py = x / (z + d), y / (z + d)
            centre = centre + r * d * (px.max() + px.min()) / 2 + u * d * (py.max() + py.min()) / 2
        rel = pts - centre
        x, y, z = rel @ r, rel @ u, rel @ f
        d = max(float(np.max(np.abs(x) / tx - z)), float(np.max(np.abs(y) / ty - z)), min_distance)
        cam = centre - d * f
        score = 0.0
        if look_at is not None and len(look_at):
            to_cam = cam[None, :2] - look_at[:, :2]
            to_cam /= np.maximum(np.linalg.norm(to_cam, axis=1, keepdims=True), 1e-9)
            face = np.c_[np.cos(facings), np.sin(facings)]
            off = np.arccos(np.clip(np.sum(face * to_cam, axis=1), -1, 1))
            score += float(np.mean(np.cos(off - 0.75)))
            hidden = np.zeros(len(look_at), bool)
            for box in occluders:
                hidden |= _segment_hits_box(np.repeat(cam[None], len(look_at), 0), look_at, box)
            score -= 2.0 * float(hidden.mean())
        cands.append((score, d, Shot(look_pose(cam, heading, pitch), heading, d)))
    # a farther camera shows everyone smaller: 30% farther than the closest heading costs 0.3
    closest = min(d for _, d, _ in cands)
    best = None
    for score, d, shot in cands:
        score -= d / closest - 1.0
        if best is None or score > best[0] + 1e-9:
            best = (score, shot)
    return best[1]


def _face_colours(mesh: trimesh.Trimesh, fallback) -> np.ndarray:
    """Per-face RGB (F, 3) floats 0..1 of a mesh; ``fallback`` for a mesh without colours."""
    vis = mesh.visual
    if vis.kind == "texture":
        vis = vis.to_color()
    if vis.kind is None or (vis.kind == "vertex" and np.all(vis.vertex_colors[:, :3] == 102)):
        return np.tile(np.asarray(fallback[:3], float) / 255, (len(mesh.faces), 1))
    return np.asarray(vis.face_colors, float)[:, :3] / 255


class _Geometry:
    """Triangles with per-face colours, kept as arrays so that lighting can be baked per shot."""

    def __init__(self, vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), int), colours=np.zeros((0, 3))):
        self.tris = np.asarray(vertices, float)[np.asarray(faces, int)].reshape(-1, 3, 3)
        self.colours = np.asarray(colours, float).reshape(-1, 3)

    @classmethod
    def of(cls, mesh: trimesh.Trimesh, fallback) -> "_Geometry":
        return cls(mesh.vertices, mesh.faces, _face_colours(mesh, fallback))

    @classmethod
    def join(cls, parts: list["_Geometry"]) -> "_Geometry":
        g = cls()
        if parts:
            g.tris = np.concatenate([p.tris for p in parts])
            g.colours = np.concatenate([p.colours for p in parts])
        return g

    def arrays(self, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vertex positions (3F, 3) and RGBA (3F, 4), Lambert lighting from ``key`` baked in."""
        return shade(self.tris, self.colours, key)

    def shaded(self, key: np.ndarray):
        """A pyrender mesh of the triangles, Lambert lighting from ``key`` baked into vertex colours."""
        if not len(self.tris):
            return None
        pos, rgba = self.arrays(key)
        prim = pyrender.Primitive(positions=pos, color_0=rgba, mode=pyrender.constants.GLTF.TRIANGLES)
        return pyrender.Mesh([prim])


def shade(tris: np.ndarray, colours: np.ndarray, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Triangles (F, 3, 3) with face colours (F, 3) as vertex positions (3F, 3) and RGBA (3F, 4),
    float32, Lambert lighting from ``key`` baked in."""
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    light = AMBIENT + SKY * n[:, 2] + KEY * np.clip(n @ -key, 0, None) + FILL * np.clip(n @ -FILL_DIR, 0, None)
    rgb = np.clip(colours * light[:, None], 0, 1)
    rgba = np.ones((len(rgb), 3, 4), np.float32)
    rgba[:, :, :3] = rgb[:, None, :]
    return tris.reshape(-1, 3).astype(np.float32), rgba.reshape(-1, 4)


# Baked lighting: a key light along the camera's heading, tilted down (faces turned to the viewer
# are lit), a fixed fill from above, ambient light brighter on upward faces.
AMBIENT, SKY, KEY, FILL = 0.42, 0.1, 0.5, 0.2
FILL_DIR = -look_pose([0, 0, 0], 0.7, -1.2)[:3, 2]


def key_light(cam_pose: np.ndarray) -> np.ndarray:
    """The key light's direction of travel for a camera pose (as vgact.views.render lights its views)."""
    heading = math.atan2(-cam_pose[1, 2], -cam_pose[0, 2])
    return -look_pose([0, 0, 0], heading, -0.6)[:3, 2]


class ActivityRenderer:
    """The scene, its cutaway walls and the mannequins, rendered offscreen.

    Lighting is baked into vertex colours on the CPU (per shot for the scene, per frame for the
    bodies) and drawn with pyrender's FLAT shader, and all static geometry is one mesh: on
    llvmpipe that is about six times faster than pyrender's lit pass over a node per object.
    """

    def __init__(self, scene: Scene, intr: Intrinsics, cutaway: float = 0.3):
        self.scene = scene
        self.intr = intr
        static, self.walls = [], []  # walls: (box, full geometry, stub geometry | None)
        for o in scene.objects:
            static.append(_Geometry.of(scene.object_mesh(o), category_colour(o.category)))
        for s in scene.structure:
            if s.kind in ("door", "ceiling"):
                continue  # doors are open passages; a ceiling would hide the room from above
            mesh = scene.structure_mesh(s)
            colour = STRUCTURE_COLOURS.get(s.kind, (200, 200, 200, 255))
            if s.kind not in CUT_KINDS:
                static.append(_Geometry.of(mesh, colour))
                continue
            stub = _wall_stub(s, mesh, cutaway)
            dim = tuple(int(c * 0.85) for c in colour[:3])
            box = s.box if s.box is not None else Box(tuple(mesh.bounds.mean(0)), tuple(np.ptp(mesh.bounds, 0)), 0.0)
            self.walls.append((box, _Geometry.of(mesh, colour), None if stub is None else _Geometry.of(stub, dim)))
        self.static = _Geometry.join(static)
        self.cut = np.zeros(len(self.walls), bool)
        # tall furniture that can hide a person (for choosing the camera heading)
        self.occluders = [o.box for o in scene.objects if o.box.top > 1.3 and o.box.size[2] > 0.8]
        self.pr = pyrender.Scene(ambient_light=np.ones(3), bg_color=np.array([0.93, 0.94, 0.96, 1.0]))
        self.camera = self.pr.add(pyrender.PerspectiveCamera(yfov=intr.yfov, znear=0.05, zfar=80.0))
        self._scene_node = None
        self._bodies: dict[str, object] = {}
        self._key = None
        self._shot_geometry = None
        self.renderer = None
        self.resize(intr.width, intr.height)

    def resize(self, width: int, height: int) -> None:
        if self.renderer is not None and (width, height) == (self.intr.width, self.intr.height):
            return
        if self.renderer is not None:
            self.renderer.delete()
        self.intr = Intrinsics(width, height, self.intr.yfov)
        try:
            self.renderer = pyrender.OffscreenRenderer(width, height)
        except Exception as e:
            raise RenderError(
                f"cannot open an offscreen GL context ({' '.join(str(e).split())[:100]}) — install libosmesa6 "
                "(make setup) and keep PYOPENGL_PLATFORM=osmesa, or set it to egl on a GPU machine") from None

    def _swap(self, node, mesh):
        if node is not None:
            self.pr.remove_node(node)
        return None if mesh is None else self.pr.add(mesh)

    def set_shot(self, cam_pose: np.ndarray, targets: np.ndarray) -> int:
        """Aim the camera; cut the walls between it and ``targets``; bake the scene's light. Returns walls cut."""
        targets = np.atleast_2d(targets)
        cam = np.repeat(np.asarray(cam_pose[:3, 3], float)[None], len(targets), 0)
        # a wall is cut when it blocks a sight line, or when it shows in the picture and begins
        # nearer the camera than every character (a wall in the foreground, or along the view)
        _, depth = self.intr.project(cam_pose, targets) if len(targets) else (None, np.array([np.inf]))
        nearest = float(depth.min())
        cut = []
        for box, _, _ in self.walls:
            hit = bool(_segment_hits_box(cam, targets, box, grow=0.05).any()) if len(targets) else False
            if not hit:
                uv, d = self.intr.project(cam_pose, box.corners())
                inside = (d > 0) & (uv[:, 0] > 0) & (uv[:, 0] < self.intr.width) & (uv[:, 1] > 0) & (uv[:, 1] < self.intr.height)
                hit = bool(inside.any()) and float(d.min()) < nearest
            cut.append(hit)
        self.cut = np.array(cut, bool)
        parts = [self.static]
        for (box, full, stub), cut in zip(self.walls, self.cut):
            if not cut:
                parts.append(full)
            elif stub is not None:
                parts.append(stub)
        self._key = key_light(cam_pose)
        self._shot_geometry = _Geometry.join(parts)
        self._scene_node = self._swap(self._scene_node, self._shot_geometry.shaded(self._key))
        self.pr.set_pose(self.camera, cam_pose)
        return int(self.cut.sum())

    def shot_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scene as the last :meth:`set_shot` lit and cut it: vertex positions, RGBA, the key light."""
        pos, rgba = self._shot_geometry.arrays(self._key)
        return pos, rgba, self._key

    def set_bodies(self, bodies: list[tuple[mq.Mannequin, mq.Pose]], layer: str = "moving") -> None:
        """Pose the mannequins of ``layer``: "moving" (posed every frame) or "still" (kept while
        its characters hold still, so that a video frame only poses who moves)."""
        geo = _Geometry()
        geo.tris, geo.colours = mq.posed_triangles(bodies)
        self._bodies[layer] = self._swap(self._bodies.get(layer), geo.shaded(self._key))

    def render(self) -> np.ndarray:
        colour, _ = self.renderer.render(self.pr, flags=pyrender.RenderFlags.FLAT)
        return np.ascontiguousarray(colour[..., :3])

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.delete()
            self.renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def sight_targets(poses: list[mq.Pose], rough: bool = False) -> np.ndarray:
    """Points of each body that should stay in sight: feet level, pelvis, head (deduplicated)."""
    out = []
    for p in poses:
        pts = body_points(p) if not rough else rough_points(p)
        feet = (pts[2] + pts[3]) / 2 if len(pts) > 3 else pts[2]
        out += [pts[0], pts[1], feet + np.array([0, 0, 0.1])]
    pts = np.array(out).reshape(-1, 3)
    return np.unique(np.round(pts / 0.1) * 0.1, axis=0) if len(pts) > 64 else pts


def rough_points(pose: mq.Pose) -> np.ndarray:
    """Head top, pelvis and feet of a pose without posing every joint (cheap; for many poses)."""
    c, s_ = math.cos(pose.yaw), math.sin(pose.yaw)
    rz = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    pelvis = np.asarray(pose.anchor) + rz @ np.asarray(pose.pelvis)
    up = rz @ mq.quat_matrix(pose.tilt) @ np.array([0.0, 0.0, 1.0])
    head = pelvis + up * (mq.NECK + 0.31)
    feet = pelvis - up * (mq.HIP_HEIGHT - 0.05)
    feet[2] = max(feet[2], 0.0)
    return np.array([head, pelvis, feet])


def frame_points(poses: list[mq.Pose], pad: float = 0.5, rough: bool = False) -> np.ndarray:
    """Points a shot must contain: each body's feet and head, widened by ``pad`` metres around it."""
    out = []
    ring = np.array([[pad, 0], [-pad, 0], [0, pad], [0, -pad]])
    for p in poses:
        pts = rough_points(p) if rough else body_points(p)
        top = pts[0, 2] + 0.15
        for dx, dy in ring:
            out.append([p.anchor[0] + dx, p.anchor[1] + dy, 0.0])
            out.append([p.anchor[0] + dx, p.anchor[1] + dy, top])
        out += list(pts)
    return np.array(out).reshape(-1, 3)


LABEL_LIFT = 0.2  # metres above the head's centre where a tag's lower edge points


def label_points(tf: dict) -> np.ndarray:
    """Where each body's tag points: above the centre of its posed head (from
    :func:`mannequin.world_transforms_many`), so that tags follow leaning, bending and lying bodies."""
    head = tf["head"]  # (C, 3, 4)
    centre = np.einsum("nab,b->na", head[:, :, :3], np.array([0.012, 0.0, 0.13])) + head[:, :, 3]
    return centre + np.array([0.0, 0.0, LABEL_LIFT])


def label_marks(timelines, mannequins, tf: dict, clips_now, crowd: int, hidden=None) -> list:
    """(point, text, colour) per character present: its number and clip, the number alone past
    ``crowd`` characters (``hidden[i]``: character ``i`` is not in the scene, so it has no tag)."""
    out = []
    many = len(timelines) > crowd
    hidden = hidden if hidden is not None else [False] * len(timelines)
    for tl, man, point, clip, gone in zip(timelines, mannequins, label_points(tf), clips_now, hidden):
        if gone:
            continue
        number = tl.character.split("_")[-1]
        out.append((point, number if many else f"{number} {clip}", man.colour))
    return out


class Labels:
    """Tags above the heads, each drawn once (text, colour) and pasted where the head is after."""

    def __init__(self):
        self._sprites: dict[tuple, np.ndarray] = {}

    def sprite(self, text: str, colour, scale: float) -> np.ndarray:
        import cv2

        key = (text, tuple(int(c) for c in colour[:3]), scale)
        if key not in self._sprites:
            (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
            img = np.empty((th + base + 3, tw + 7, 3), np.uint8)
            img[:] = key[1]
            lum = 0.299 * colour[0] + 0.587 * colour[1] + 0.114 * colour[2]
            ink = (0, 0, 0) if lum > 150 else (255, 255, 255)
            cv2.putText(img, text, (3, th + 2), cv2.FONT_HERSHEY_SIMPLEX, scale, ink, 1, cv2.LINE_AA)
            self._sprites[key] = img
        return self._sprites[key]

    def draw(self, img: np.ndarray, intr: Intrinsics, cam_pose: np.ndarray, labels, caption: str | None = None,
             copy: bool = True) -> np.ndarray:
        """Small tags above the heads (in the characters' colours) and a caption in the corner
        (on ``img`` itself when not ``copy`` and it is a contiguous array)."""
        import cv2

        out = np.ascontiguousarray(img.copy() if copy else img)
        h, w = out.shape[:2]
        scale = 0.38 if w < 800 else 0.45
        for head, text, colour in labels:
            uv, depth = intr.project(cam_pose, np.asarray(head, float)[None])
            if depth[0] <= 0:
                continue
            sp = self.sprite(text, colour, scale)
            u, v = int(round(uv[0, 0])), int(round(uv[0, 1])) - 6
            x0, y0 = u - sp.shape[1] // 2, v - sp.shape[0]
            if x0 < 0 or y0 < 0 or x0 + sp.shape[1] >= w or v >= h:
                continue
            out[y0:v, x0:x0 + sp.shape[1]] = sp
        if caption:
            (tw, th), base = cv2.getTextSize(caption, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
            cv2.rectangle(out, (0, 0), (tw + 12, th + base + 10), (32, 32, 36), -1)
            cv2.putText(out, caption, (6, th + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (240, 240, 240), 1, cv2.LINE_AA)
        return out


def draw_labels(img: np.ndarray, intr: Intrinsics, cam_pose: np.ndarray, labels: list[tuple[np.ndarray, str, tuple]],
                caption: str | None = None) -> np.ndarray:
    """Small tags above the heads (in the characters' colours) and a caption in the corner."""
    return Labels().draw(img, intr, cam_pose, labels, caption)
