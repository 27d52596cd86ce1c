"""The scene as `vgact activity` reasons about it: objects with their areas and affordances,
walks along the scene graph, and which seat serves which table, desk or screen.

A walk between two objects goes along the scene graph: from the first object to the centre of
its area, along the shortest chain of adjacent areas (edge lengths: distances between area
centres), to the second object; inside one area it is a straight line. That is the path a
character's ``thought`` names when the reference changes (``area_1:object_5-bed -> area_2 ->
area_0:object_0-sink``), and the distance by which the built-in reasoner picks the nearest
suitable object.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property

import networkx as nx
import numpy as np

from .. import vocabulary
from ..errors import BadInput
from ..scene import Box
from .knowledge import Category, Knowledge

AREA_RE = re.compile(r"\barea_\d+\b")


@dataclass(eq=False)
class Obj:
    """One object of the scene, with what the knowledge base says about its category."""

    name: str
    category: str
    kind: str | None
    """The knowledge base's name of the category (``office_chair`` -> ``chair``), None if unknown."""
    entry: Category | None
    area: str
    box: Box
    room: str | None = None
    room_type: str | None = None
    support: str | None = None
    sit: int = 0
    lie: int = 0
    stand: int = 0

    @cached_property
    def xy(self) -> np.ndarray:
        return np.array(self.box.center[:2], float)

    def capacity(self, pose: str) -> int:
        """How many people can be in ``pose`` at this object at once."""
        if pose == "sitting":
            return self.sit
        if pose == "lying":
            return self.lie
        return self.stand


def _rect_gap(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two convex floor polygons (0 when they overlap)."""
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() < pb.min() or pb.max() < pa.min():
                break
        else:
            continue
        break
    else:
        return 0.0  # no separating axis: they overlap

    best = math.inf
    for P, Q in ((a, b), (b, a)):
        s0 = Q
        d = np.roll(Q, -1, axis=0) - Q  # the polygon's edges
        rel = P[:, None, :] - s0[None, :, :]
        t = np.clip(np.einsum("pek,ek->pe", rel, d) / np.maximum(np.einsum("ek,ek->e", d, d), 1e-12), 0.0, 1.0)
        gap = np.linalg.norm(rel - t[..., None] * d[None], axis=2)
        best = min(best, float(gap.min()))
    return best


def _nearest_point(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The point of a convex floor polygon nearest to ``p`` (``p`` itself when inside)."""
    best, point = math.inf, p
    inside = True
    for i in range(len(poly)):
        s0, s1 = poly[i], poly[(i + 1) % len(poly)]
        d = s1 - s0
        if d[0] * (p[1] - s0[1]) - d[1] * (p[0] - s0[0]) < 0:
            inside = False
        t = np.clip(((p - s0) @ d) / max(d @ d, 1e-12), 0.0, 1.0)
        q = s0 + t * d
        dist = float(np.linalg.norm(p - q))
        if dist < best:
            best, point = dist, q
    return p if inside else point


@dataclass
class World:
    """Objects, areas and the scene graph (see the module docstring)."""

    kb: Knowledge
    objects: dict[str, Obj]
    areas: dict[str, list[str]]
    adjacent: dict[str, set[str]]
    area_xy: dict[str, np.ndarray]
    rooms: dict[str, str] = field(default_factory=dict)
    """Room id -> room type."""

    # --- construction ------------------------------------------------------------------------
    inferred: dict[str, str] = field(default_factory=dict)
    """Room id (or area, in a scene without rooms) -> the room type inferred from its objects."""
    entrances: list = field(default_factory=list)
    """The scene's entrances (vgact.entrances.Entrance), set by the activity stage or from activity.json."""
    venue: str | None = None
    """The venue (scene type) the activity is in, set by the activity stage or from activity.json: a
    need for a kind of scene (the menu needs a place that serves food) is met by the venue itself."""
    reach_from: dict[str, set[str]] = field(default_factory=dict)
    """Object used from a seat -> the seats with a sitting point in its reach (affordances.json's)."""
    out_of_reach: set[tuple[str, str]] = field(default_factory=set)
    """(object, verb) done standing at it that place can serve nowhere (affordances.json's ``in_reach``)."""

    @classmethod
    def from_artifacts(cls, kb: Knowledge, scene: dict, areas_json: dict, graph: dict, affordances=None) -> "World":
        """From scene.json, areas.json and scene_graph.json (as read by the stage); the capacities
        from ``affordances`` (vgact.affordance.Affordances, affordances.json) where given."""
        from ..scenegraph.checks import scene_graph_errors

        errors = scene_graph_errors(graph)
        if errors:
            raise BadInput(
                f"scene_graph.json: {errors[0]} — name only areas listed in $.areas, or rerun 'vgact scene-graph'"
            )
        rooms = {r["id"]: vocabulary.room_type(r.get("type")) for r in scene.get("rooms", [])}
        by_name = {f"object_{o['id']}-{o['category']}": o for o in scene["objects"]}
        supports = areas_json.get("supports") or {}
        areas = {a: list(body["objects"]) for a, body in graph["areas"].items()}
        objects: dict[str, Obj] = {}
        for a, names in areas.items():
            for n in names:
                o = by_name.get(n)
                if o is None:
                    raise BadInput(
                        f"scene_graph.json: {a} lists {n}, which is not in scene.json — rerun 'vgact areas' "
                        "and the stages after it"
                    )
                box = Box.from_json(o["box"])
                entry = kb.category(o["category"]) or shape_entry(kb, box)
                caps = affordances.capacities(n) if affordances is not None else None
                objects[n] = Obj(
                    n,
                    o["category"],
                    entry.name if entry else None,
                    entry,
                    a,
                    box,
                    o.get("room"),
                    rooms.get(o.get("room")),
                    supports.get(n),
                    *(caps or _kb_capacities(entry, box)),
                )
        adjacent = {a: set(body.get("adjacent", [])) for a, body in graph["areas"].items()}
        for e in graph.get("edges", []):
            adjacent.setdefault(e["a"], set()).add(e["b"])
            adjacent.setdefault(e["b"], set()).add(e["a"])
        cent = areas_json.get("centroids") or {}
        area_xy = {}
        for a, names in areas.items():
            if a in cent:
                area_xy[a] = np.array(cent[a][:2], float)
            else:
                area_xy[a] = np.mean([objects[n].xy for n in names], axis=0)
        world = cls(kb, objects, areas, adjacent, area_xy, rooms)
        for n in objects if affordances is not None else ():
            r = affordances.reach_from(n)
            if r is not None:
                world.reach_from[n] = {s for s, ix in r.items() if ix}
            world.out_of_reach |= {(n, v) for v in affordances.out_of_reach(n)}
        world._infer_rooms()
        return world

    def _infer_rooms(self) -> None:
        """Give rooms without a type (and, in a scene without rooms, each area) the type their
        objects score highest for in rooms.toml, where it reaches that type's min_score."""
        groups: dict[str, list[Obj]] = {}
        for o in self.objects.values():
            if o.room is not None and self.rooms.get(o.room):
                continue
            key = o.room if o.room is not None else o.area
            groups.setdefault(key, []).append(o)
        for key in sorted(groups):
            counts: dict[str, int] = {}
            for o in groups[key]:
                if o.kind:
                    counts[o.kind] = counts.get(o.kind, 0) + 1
            best, best_s = None, 0.0
            for k in sorted(self.kb.room_kinds.values(), key=lambda k: k.name):
                sc = sum(w * min(counts.get(c, 0), 4) for c, w in k.signs.items())
                if sc >= k.min_score and sc > best_s:
                    best, best_s = k.name, sc
            if best is None:
                continue
            self.inferred[key] = best
            for o in groups[key]:
                o.room_type = best

    def entrance(self) -> tuple[str, str]:
        """(where, the object nearest to it) for someone arriving or leaving: the first entrance
        (vgact.entrances), or, where none is known, the edge of the scene nearest to its objects' centre."""
        if self.entrances:
            e = self.entrances[0]
            where = f"the entrance ({e.door})" if e.kind == "door" else "the edge of the scene"
            return where, self.near_entrance(e)
        pts = np.array([o.xy for o in self.objects.values()])
        names = list(self.objects)
        lo, hi = pts.min(0), pts.max(0)
        mid = (lo + hi) / 2
        # the side of the bounding box nearest the middle: the scene's edge
        cands = [
            np.array([mid[0], lo[1]]),
            np.array([mid[0], hi[1]]),
            np.array([lo[0], mid[1]]),
            np.array([hi[0], mid[1]]),
        ]
        p = min(cands, key=lambda q: (float(np.linalg.norm(q - mid)), float(q[0]), float(q[1])))
        k = int(np.argmin(np.linalg.norm(pts - p, axis=1)))
        return "the edge of the scene", names[k]

    def near_entrance(self, e) -> str:
        """The object nearest to entrance ``e``'s point (where an arrival's first walk is measured from)."""
        p = np.asarray(e.point, float)
        return min(self.objects, key=lambda n: (round(float(np.linalg.norm(self.objects[n].xy - p)), 3), n))

    def entrance_for(self, ref: str | None):
        """The entrance nearest to object ``ref`` (None: the first one; no entrances: None)."""
        if not self.entrances:
            return None
        if ref is None or ref not in self.objects:
            return self.entrances[0]
        from ..entrances import nearest

        return nearest(self.entrances, self.objects[ref].xy)

    def only(self, keys: set[str] | frozenset[str]) -> "World":
        """The part of this world in rooms (or, for objects without a room, areas) ``keys``: for
        counting a venue's roles over the rooms it has (walks still go through the whole scene)."""
        objs = {n: o for n, o in self.objects.items() if (o.room if o.room is not None else o.area) in keys}
        areas = {a: [n for n in names if n in objs] for a, names in self.areas.items()}
        sub = World(
            self.kb, objs, {a: v for a, v in areas.items() if v}, self.adjacent, self.area_xy, self.rooms, self.inferred
        )
        sub.reach_from, sub.out_of_reach = self.reach_from, self.out_of_reach
        return sub

    def zone_of(self, name: str) -> str:
        """The room id of object ``name``, or its area where it has no room."""
        o = self.objects[name]
        return o.room if o.room is not None else o.area

    # --- the scene graph ---------------------------------------------------------------------
    @cached_property
    def workstations(self) -> list[tuple[str, str]]:
        """(seat, desk) pairs, one seat per desk and one desk per seat (desks with a computer first)."""
        desks = self.of_kind(*self.kb.kind_list("work_at"))
        with_pc = {
            self.objects[o.support].name
            for o in self.of_kind(*self.kb.kind_list("work_on"))
            if o.support in self.objects
        }
        desks.sort(key=lambda d: (d.name not in with_pc,))
        taken: set[str] = set()
        out = []
        for d in desks:
            for s in self.seats_of(d.name):
                if s not in taken and self.objects[s].kind in self.kb.kinds("work_seat"):
                    taken.add(s)
                    out.append((s, d.name))
                    break
        return out

    @cached_property
    def _graph(self) -> nx.Graph:
        g = nx.Graph()
        g.add_nodes_from(self.areas)
        for a, nbrs in self.adjacent.items():
            for b in nbrs:
                if a in self.areas and b in self.areas:
                    g.add_edge(a, b, weight=float(np.linalg.norm(self.area_xy[a] - self.area_xy[b])) + 0.1)
        return g

    @cached_property
    def _paths(self) -> dict:
        return dict(nx.all_pairs_dijkstra(self._graph, weight="weight"))

    def area_path(self, a: str, b: str) -> list[str] | None:
        """The shortest chain of adjacent areas from ``a`` to ``b`` (both included), or None."""
        if a == b:
            return [a]
        dist, paths = self._paths.get(a, ({}, {}))
        return list(paths[b]) if b in paths else None

    def walk(self, a: str, b: str) -> float:
        """Metres walked from object ``a`` to object ``b`` along the scene graph (inf: no path)."""
        oa, ob = self.objects[a], self.objects[b]
        if oa.area == ob.area:
            return float(np.linalg.norm(oa.xy - ob.xy))
        dist, _ = self._paths.get(oa.area, ({}, {}))
        if ob.area not in dist:
            return math.inf
        return (
            float(np.linalg.norm(oa.xy - self.area_xy[oa.area]))
            + dist[ob.area]
            + float(np.linalg.norm(self.area_xy[ob.area] - ob.xy))
        )

    def path_text(self, a: str, b: str) -> str:
        """``area_1:object_5-bed -> area_2 -> area_0:object_0-sink``, the walk from ``a`` to ``b``."""
        oa, ob = self.objects[a], self.objects[b]
        chain = self.area_path(oa.area, ob.area) or [oa.area, ob.area]
        if len(chain) == 1:
            return f"{oa.area}:{a} -> {ob.area}:{b}"
        return " -> ".join([f"{oa.area}:{a}"] + chain[1:-1] + [f"{ob.area}:{b}"])

    def is_walk(self, chain: list[str]) -> bool:
        """Whether consecutive areas of ``chain`` are adjacent (repeats allowed)."""
        return all(x == y or y in self.adjacent.get(x, ()) for x, y in zip(chain, chain[1:]))

    def walk_in(self, text: str, start: str, end: str) -> list[str] | None:
        """The chain of areas written in ``text`` that walks from ``start`` to ``end`` through
        adjacent areas (the first such run of area names), or None."""
        names = AREA_RE.findall(text or "")
        chain = [n for i, n in enumerate(names) if i == 0 or n != names[i - 1]]
        for i, a in enumerate(chain):
            if a != start:
                continue
            for j in range(i, len(chain)):
                if not self.is_walk(chain[i : j + 1]):
                    break
                if chain[j] == end and j > i:
                    return chain[i : j + 1]
        return None

    # --- what serves what --------------------------------------------------------------------
    @cached_property
    def seats(self) -> list[Obj]:
        """Objects people sit on."""
        return [o for o in self.objects.values() if o.sit > 0]

    @cached_property
    def _serving(self) -> dict[str, list[str]]:
        """Object -> the seats it is used from (nearest first)."""
        out: dict[str, list[str]] = {}
        seats = self.seats
        if not seats:
            return out
        seat_xy = np.array([s.xy for s in seats])
        seat_rad = np.array([0.5 * math.hypot(*s.box.size[:2]) for s in seats])
        for o in self.objects.values():
            e = o.entry
            if e is None or not (e.reach or e.watch) or o.sit > 0:
                continue
            base = self.objects.get(o.support) if o.support else None
            ref = base if base is not None and base.entry is not None and base.entry.reach else o
            if e.watch:
                found = []
                d = np.linalg.norm(seat_xy - o.xy, axis=1)
                for k in np.flatnonzero(d <= e.watch):
                    s = seats[k]
                    if s.room and o.room and s.room != o.room:
                        continue
                    if not (s.room and o.room) and s.area != o.area and s.area not in self.adjacent.get(o.area, ()):
                        continue
                    to = (o.xy - s.xy) / max(d[k], 1e-6)
                    if s.box.front @ to > 0.7 and o.box.front @ (-to) > 0.3:
                        found.append((float(d[k]), s.name))
                out[o.name] = [n for _, n in sorted(found)]
                continue
            reach = max(e.reach, ref.entry.reach if ref.entry else 0.0)
            rad = 0.5 * math.hypot(*ref.box.size[:2])
            d = np.linalg.norm(seat_xy - ref.xy, axis=1)
            found = []
            fp = ref.box.footprint()
            for k in np.flatnonzero(d <= rad + seat_rad + reach):
                s = seats[k]
                if s.name in (o.support, ref.support):
                    continue  # a laptop lying on a bed is not used from the bed's edge, back turned to it
                gap = _rect_gap(fp, s.box.footprint())
                if gap > reach:
                    continue
                to = _nearest_point(fp, s.xy) - s.xy
                n = np.linalg.norm(to)
                if n > 1e-6 and s.box.front @ (to / n) < 0.5:
                    continue  # the seat does not face it (a neighbour's chair, a chair turned away)
                found.append((gap, float(d[k]), s.name))
            if o.name in self.reach_from:  # (only seats with a point in place's reach: affordances.json)
                found = [f for f in found if f[2] in self.reach_from[o.name]]
            out[o.name] = [n for _, _, n in sorted(found)]
        return out

    def seats_of(self, name: str) -> list[str]:
        """The seats from which object ``name`` is used (a table's chairs, a tv's sofa)."""
        return self._serving.get(name, [])

    @cached_property
    def _served_by(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for o, seats in self._serving.items():
            for s in seats:
                out.setdefault(s, []).append(o)
        return out

    def served_by(self, seat: str) -> list[str]:
        """The objects used from ``seat`` (the table in front of a chair, the tv it faces)."""
        return self._served_by.get(seat, [])

    def anchor(self, name: str) -> str:
        """Where one goes to be with someone at ``name``: the table, desk or bar a seat serves,
        else the object itself."""
        for o in self.served_by(name):
            e = self.objects[o].entry
            if e is not None and e.reach and not e.watch:
                return o
        return name

    def of_kind(self, *kinds: str) -> list[Obj]:
        """Objects whose knowledge-base category is one of ``kinds`` (in the order given)."""
        want = {k: i for i, k in enumerate(kinds)}
        return sorted((o for o in self.objects.values() if o.kind in want), key=lambda o: (want[o.kind], _oid(o.name)))

    def count(self, kind: str) -> int:
        """How many objects of knowledge-base category ``kind`` the scene has."""
        return sum(1 for o in self.objects.values() if o.kind == kind)

    @cached_property
    def room_types(self) -> set[str]:
        """The room types present (given or inferred)."""
        return {t for t in self.rooms.values() if t} | set(self.inferred.values())

    @cached_property
    def _kinds_present(self) -> set[str]:
        return {o.kind for o in self.objects.values() if o.kind}

    @cached_property
    def _near(self) -> dict:
        return {}

    def near(self, name: str, kinds: tuple[str, ...], within: float) -> bool:
        """Whether an object of ``kinds`` lies within ``within`` m (footprint gap) of ``name``
        (or stands on it)."""
        key = (name, tuple(kinds), within)
        got = self._near.get(key)
        if got is None:
            got = self._near[key] = self._is_near(name, tuple(kinds), within)
        return got

    def _is_near(self, name: str, kinds: tuple[str, ...], within: float) -> bool:
        o = self.objects[name]
        fp = o.box.footprint()
        for x in self.of_kind(*kinds):
            if x.name == name or x.support == name:
                return True
            if float(np.linalg.norm(x.xy - o.xy)) > within + 0.5 * (
                math.hypot(*x.box.size[:2]) + math.hypot(*o.box.size[:2])
            ):
                continue
            if _rect_gap(fp, x.box.footprint()) <= within:
                return True
        return False

    def unmet(self, verb: str, ref: str, target: str | None = None) -> str | None:
        """Why ``verb`` cannot be done at ``ref`` (and ``target``) here (affordances.toml's
        ``[needs]``; affordances.json's ``in_reach``), or None when nothing is missing."""
        if (ref, verb) in self.out_of_reach:
            return f"{verb} at {ref} has no floor in reach (affordances.json)"
        need = self.kb.needs.get(verb)
        if need is None or ref not in self.objects:
            return None
        places = [ref] + ([target] if target in self.objects else [])
        if need.at and not any(self.objects[p].kind in need.at for p in places):
            return f"{verb} needs {' or '.join(need.at)}"
        if need.near and not any(self.near(p, need.near, need.within) for p in places):
            return f"{verb} needs {' or '.join(need.near)} in reach"
        if need.scene and not (set(need.scene) & (self._kinds_present | self.room_types | {self.venue})):
            return f"{verb} needs {' or '.join(need.scene[:4])} in the scene"
        rt = self.objects[ref].room_type
        if need.rooms and rt and rt not in need.rooms:
            return f"{verb} belongs in {' or '.join(need.rooms)}, not in a {rt.replace('_', ' ')}"
        return None

    def same_zone(self, a: str, b: str) -> bool:
        """Whether ``b`` is in the room of ``a`` (without rooms: its area or an adjacent one)."""
        oa, ob = self.objects[a], self.objects[b]
        if oa.room and ob.room:
            return oa.room == ob.room
        return ob.area == oa.area or ob.area in self.adjacent.get(oa.area, ())

    def lie_room(self, name: str) -> int:
        """Seats a person lying on ``name`` takes (a sofa's whole length; one side of a double bed)."""
        o = self.objects[name]
        return max(1, -(-o.sit // o.lie)) if o.sit and o.lie else 1

    def describe(self, name: str) -> str:
        """``object_5-chair`` with what it affords, for prompts: ``sit (1)``, ``lie (2)``."""
        o = self.objects[name]
        bits = []
        if o.sit:
            bits.append(f"sit {o.sit}")
        if o.lie:
            bits.append(f"lie {o.lie}")
        return f"{name} ({', '.join(bits)})" if bits else name


def _kb_capacities(entry: Category | None, box: Box) -> tuple[int, int, int]:
    """(sit, lie, stand) from the knowledge base alone, where no affordances.json is at hand (a
    world built without a work dir); a stage reads them from vgact.affordance."""
    if entry is None:
        return 0, 0, 0
    return entry.sit_capacity(box.size), entry.lie_capacity(box.size), entry.stand_capacity(box.size)


def shape_entry(kb: Knowledge, box: Box) -> Category | None:
    """What an object of a category nobody knows affords by its shape, where that is safe: a box
    at seat height (top 0.38–0.55 m) with a flat top at least 0.35 m deep and no taller than it
    is wide can be sat on (the knowledge base's ``box_seat``); anything else affords nothing."""
    w, d, h = (float(v) for v in box.size)
    bottom = float(box.center[2]) - h / 2
    top = bottom + h
    if abs(bottom) < 0.05 and 0.38 <= top <= 0.55 and min(w, d) >= 0.35 and max(w, d) <= 3.0:
        return next((kb.categories[k] for k in kb.kind_list("shape_seat")), None)
    return None


def _oid(name: str) -> int:
    try:
        return int(name.split("_", 1)[1].split("-", 1)[0])
    except (IndexError, ValueError):
        return 1 << 30


def knowledge_in_use(entry: dict | None) -> str | None:
    """The user's knowledge file (``[activity] knowledge``) the activity stage ran with, from its
    ledger entry (None: the built-in knowledge base)."""
    settings = (entry or {}).get("settings")
    return (settings.get("knowledge") or None) if isinstance(settings, dict) else None


def packs_in_use(entry: dict | None) -> tuple[str, ...]:
    """The --knowledge packs a stage ran with, from its ledger entry's options (docs/packs.md)."""
    got = ((entry or {}).get("options") or {}).get("knowledge") or ()
    return tuple(str(p) for p in got) if isinstance(got, list) else ()


def plan_world(
    scene: dict,
    areas: dict,
    graph: dict,
    *,
    knowledge_file: str | None = None,
    packs=(),
    kb: Knowledge | None = None,
    scene_path=None,
    activity: dict | None = None,
    affordances=None,
) -> World:
    """The world an activity is planned and checked in: the one place it is built, by the activity
    stage, its checks, `vgact validate` and evaluation alike. The knowledge base is ``kb`` or the
    built-in one merged with ``knowledge_file`` (the user's ``[activity] knowledge``) and ``packs``
    (--knowledge); the
    entrances are the activity's own (a hand-edited entrance stays where it was put), else those
    found in the scene at ``scene_path`` (vgact.entrances), else none. Seats and capacities are
    ``affordances`` (affordances.json, vgact.affordance) where given."""
    from . import knowledge
    from .. import entrances
    from ..scene import load_scene

    kb = kb if kb is not None else knowledge.load(knowledge_file or None, packs)
    world = World.from_artifacts(kb, scene, areas, graph, affordances)
    world.venue = (activity or {}).get("scene_type")
    if activity is not None and activity.get("entrances"):
        world.entrances = [entrances.Entrance.from_json(e) for e in activity["entrances"]]
    elif scene_path is not None:
        world.entrances = entrances.find(load_scene(scene_path, check_meshes=False))
    return world
