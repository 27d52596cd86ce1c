"""Bridge views: candidates that join the candidate view graph's components.

In a large scene random cameras make islands: each view marks one or two objects, and views of
neighbouring furniture share nothing, so no selection can join them. After a first round of
candidates is rendered, the components of the candidate graph (views adjacent when they share
an object) are joined Kruskal-fashion by their nearest pairs of objects that can be seen
together (two per join), and for each pair a few cameras are placed to frame both: on free floor around the pair, where both
boxes fit in the frame with a margin (the out-of-view filter) and the smaller of them is
estimated to fill the most pixels (the 4% filter), with a clear sight line (walls only) to both. Objects of neighbouring rooms pair up too, when a doorway lets
a camera see both; that is what joins rooms through their doors.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np

from ..floorplan import FloorGrid
from ..scene import Scene

MAX_PAIR_GAP = 6.0  # metres between two objects' centres that one view can still show at 4% each
ANGLES = np.radians(np.arange(0, 360, 20))


def candidate_components(cover: list[set], min_shared: int = 1) -> list[set]:
    """Components of the graph of all candidates with marks, as sets of the objects they mark."""
    by_object: dict = {}
    for i, c in enumerate(cover):
        for o in c:
            by_object.setdefault(o, []).append(i)
    g = nx.Graph()
    g.add_nodes_from(i for i, c in enumerate(cover) if c)
    for views in by_object.values():
        g.add_edges_from(zip(views, views[1:]))  # views sharing an object form a chain: enough for components
    if min_shared > 1:  # only then does the count of shared objects matter
        g = nx.Graph((a, b) for a, b in itertools.combinations(g.nodes, 2) if len(cover[a] & cover[b]) >= min_shared)
        g.add_nodes_from(i for i, c in enumerate(cover) if c)
    return [set().union(*(cover[i] for i in comp)) for comp in nx.connected_components(g)]


def _sight_clear(walls: FloorGrid, a: np.ndarray, b: np.ndarray, end: float = 0.25) -> bool:
    """No wall cell on the segment a-b, leaving out ``end`` metres at b (a picture's centre is
    against its wall)."""
    length = float(np.linalg.norm(b - a))
    if length <= end:
        return True
    n = max(2, int(length / (walls.resolution * 0.5)) + 1)
    pts = a + (b - a) * np.linspace(0.0, 1.0 - end / length, n)[:, None]
    rc = walls.to_cell(pts)
    return not walls.blocked[rc[:, 0], rc[:, 1]].any()


_UNIT = np.array([[x, y, z] for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1) if (x, y, z) != (0, 0, 0)]) / 2


def _box_points(b) -> np.ndarray:
    """26 points on a box's surface (corners, edge midpoints, face centres), world coordinates."""
    return (_UNIT * np.asarray(b.size)) @ b.transform()[:3, :3].T + np.asarray(b.center)


def _frame(p: np.ndarray, boxes, eye: float, hfov: float, vfov: float, outside: float = 0.25):
    """Heading, pitch and the smaller estimated pixel share of the boxes seen from ``p``, or None
    when more than ``outside`` of either box's surface points falls out of the frame (the marks'
    out-of-view filter allows 20%)."""
    pts = [_box_points(b) for b in boxes]
    az = [np.arctan2(q[:, 1] - p[1], q[:, 0] - p[0]) for q in pts]
    el = [np.arctan2(q[:, 2] - eye, np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])) for q in pts]
    ref = float(az[0][0])
    az = [(a - ref + math.pi) % (2 * math.pi) - math.pi for a in az]
    lo, hi = min(a.min() for a in az), max(a.max() for a in az)
    heading = ref + (lo + hi) / 2
    pitch = float(np.clip((min(e.min() for e in el) + max(e.max() for e in el)) / 2, -0.9, -0.05))
    shares = []
    for a, e in zip(az, el):
        da, de = a - (lo + hi) / 2, e - pitch
        # a pinhole frame: inside when the tangents fall within the half-widths
        inside = (np.abs(np.tan(da)) <= math.tan(hfov / 2)) & (np.abs(da) < math.pi / 2) & \
            (np.abs(np.tan(de)) <= math.tan(vfov / 2))
        if 1.0 - inside.mean() > outside:
            return None
        shares.append(0.7 * (np.ptp(a) * np.ptp(e)) / (hfov * vfov))  # a box's hull is ~0.7 of its span
    return heading, pitch, min(shares)


def bridge_cameras(scene: Scene, cover: list[set], free: np.ndarray, grid: FloorGrid, walls: FloorGrid,
                   yfov: float, aspect: float, eye_height: float, tried: set | None = None,
                   per_component: int = 3, per_pair: int = 6, min_share: float = 0.035
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (N, 2), headings (N,) and pitches (N,) of bridge views (see the module docstring).

    ``free`` is the camera-clearance mask of ``grid``; ``walls`` the structure-only grid for sight
    lines; ``tried`` collects the object pairs framed so far (a later round skips them).
    """
    comps = candidate_components(cover)
    tried = set() if tried is None else tried
    if len(comps) < 2:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    by_name = scene.by_name
    comp_objs = [sorted(c) for c in comps]
    centres = [np.array([by_name[o].box.center[:2] for o in objs]) for objs in comp_objs]
    hfov = 2 * math.atan(math.tan(yfov / 2) * aspect)
    # every plausible pair between two components, nearest first; then Kruskal over components,
    # so that one round proposes a spanning forest of joins (and a second pair per join)
    cand = []
    for i, j in itertools.combinations(range(len(comps)), 2):
        d = np.linalg.norm(centres[i][:, None] - centres[j][None], axis=2)
        for a, b in zip(*np.nonzero(d <= MAX_PAIR_GAP)):
            pair = tuple(sorted((comp_objs[i][a], comp_objs[j][b])))
            if pair not in tried:
                cand.append((float(d[a, b]), pair, i, j))
    parent = list(range(len(comps)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    pairs, per_join = [], {}
    for _, pair, i, j in sorted(cand):
        key = (min(root(i), root(j)), max(root(i), root(j)))
        if key[0] == key[1] and per_join.get((i, j), 0) == 0:
            continue
        if per_join.get((i, j), 0) >= per_component:
            continue
        oa, ob = by_name[pair[0]], by_name[pair[1]]
        ca, cb = np.array(oa.box.center[:2]), np.array(ob.box.center[:2])
        # one view shows both only where they see each other: the same room, or through a doorway
        if not ((oa.room is not None and oa.room == ob.room)
                or (_sight_clear(walls, ca, cb) and _sight_clear(walls, cb, ca))):
            continue
        pairs.append(pair)
        per_join[(i, j)] = per_join.get((i, j), 0) + 1
        parent[root(i)] = root(j)
    pos, head, pitch = [], [], []
    for a, b in pairs:
        tried.add((a, b))
        boxes = (by_name[a].box, by_name[b].box)
        pa, pb = np.array(boxes[0].center[:2]), np.array(boxes[1].center[:2])
        mid = (pa + pb) / 2
        found = []
        for dist in np.arange(0.8, 4.6, 0.3):
            for t in ANGLES:
                p = mid + dist * np.array([math.cos(t), math.sin(t)])
                r, c = grid.to_cell(p)[0]
                if not free[r, c]:
                    continue
                f = _frame(p, boxes, eye_height, hfov, yfov)
                if f is None or f[2] < min_share:
                    continue
                found.append((-f[2], float(dist), float(t), p, f))
        kept: list = []
        for *_, p, f in sorted(found, key=lambda x: x[:3]):
            if any(np.linalg.norm(p - q) < 0.5 for q, _ in kept):
                continue
            if _sight_clear(walls, p, pa) and _sight_clear(walls, p, pb):
                kept.append((p, f))
            if len(kept) == per_pair:
                break
        for p, (h, pt, _) in kept:
            pos.append(p)
            head.append(h)
            pitch.append(pt)
    return np.array(pos).reshape(-1, 2), np.array(head), np.array(pitch)
