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


def _frame(p: np.ndarray, boxes, eye: float, hfov: float, vfov: float):
    """Heading, pitch and the smaller estimated pixel share of the boxes seen from ``p``, or None
    when they do not all fit in the frame (with a margin: the marks' out-of-view filter)."""
    spans = []
    for b in boxes:
        c = b.corners()
        rel = c[:, :2] - p
        spans.append((np.arctan2(rel[:, 1], rel[:, 0]), np.arctan2(c[:, 2] - eye, np.hypot(rel[:, 0], rel[:, 1]))))
    az = np.concatenate([s[0] for s in spans])
    ref = az[0]
    az = (az - ref + math.pi) % (2 * math.pi) - math.pi
    el = np.concatenate([s[1] for s in spans])
    if az.max() - az.min() > 0.95 * hfov or el.max() - el.min() > 0.95 * vfov:
        return None
    heading = ref + (az.max() + az.min()) / 2
    pitch = float(np.clip((el.max() + el.min()) / 2, -0.9, -0.05))
    if el.min() < pitch - 0.5 * vfov or el.max() > pitch + 0.5 * vfov:
        return None
    shares = []
    for a, e in spans:
        a = (a - ref + math.pi) % (2 * math.pi) - math.pi
        shares.append(0.7 * (a.max() - a.min()) * (e.max() - e.min()) / (hfov * vfov))  # a box's hull is ~0.7 of its span
    return heading, pitch, min(shares)


def bridge_cameras(scene: Scene, cover: list[set], free: np.ndarray, grid: FloorGrid, walls: FloorGrid,
                   yfov: float, aspect: float, eye_height: float, tried: set | None = None,
                   per_component: int = 3, per_pair: int = 3, min_share: float = 0.045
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
