"""What each object affords, computed once: WORK/affordances.json, read by every later stage.

Per object: the uses the knowledge base gives its category (verb and pose), whether it blocks
walking, and for each pose how many people take it at once and where: sitting and lying points
(hip and pelvis, with the facing or the head's direction) from the seat estimator of
:mod:`vgact.placement.sitting` (an L-shaped sofa's along both arms), kept only where the feet
have floor and free floor is within a step; standing points on free floor beside it. The
capacity of a pose is the number of its points, capped by a fixed number in the knowledge base
(a chair holds 1, a bed seats 2); a category the seat estimator does not know (a trash can, a
box nobody named) has no seat. An object used from a seat (a table, a desk, a bar counter) has
its reach: the distance place holds a seated user to (its verbs' D), and per seat the sitting
points from which it is in that reach, facing it; the activity seats people to use it only
there (vgact/activity/world.py), and place moves a seated user it cannot serve
(vgact/placement/reach.py). A use done standing that place can meet nowhere on the floor (a
coffee machine facing a wall) says ``in_reach`` false, and the activity does not plan it. The
activity stage writes it (it is the first stage that reads the knowledge), and its reasoner and
checks, `vgact validate`, place and evaluate read their seats and capacities from it, so a plan
one stage accepts no later stage refuses. A hand edit (a capacity lowered, a point moved) is
honoured by all of them and makes the later stages stale.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .placement.config import PlaceConfig

SCHEMA = "vgact.affordances/1"
POSE_KEYS = {"sitting": "sit", "lying": "lie", "standing": "stand"}
"""Pose -> its key in an object's entry."""
APPROACH = 0.9  # metres from a sitting point to free floor at most (place's seat approach, vgact/placement/site.py)
BED_SIDE = 1.0  # metres from a bed's (sofa's) footprint to free floor at most, for lying
STAND_REACH = 0.6  # metres from a footprint to where one stands to use it
STAND_SPACING = 0.5  # metres between standing points
MAX_STAND_POINTS = 4
SEATED_RADIUS = PlaceConfig.seated_radius  # metres: place's seated body disc, whose gap to a target counts
HEAD_TURN = PlaceConfig.head_yaw_max  # radians a seated head turns from the seat's facing at most
FRONT_COS = 0.9  # place's front row is met (C < 0.05) within about 25 degrees of the object's front


def _points(spots) -> list[dict]:
    return [s.to_json() for s in spots]


def _capacity(fixed: int, per_width: float, points: int) -> int:
    """A pose's capacity: the points, capped by a fixed number of the knowledge base; 0 where the
    knowledge base gives the pose neither a number nor a width."""
    if fixed:
        return min(fixed, points)
    return points if per_width else 0


def _stand_points(site, name: str, obj, want: int) -> list[dict]:
    """Up to ``want`` standing points on free floor within reach, the one nearest its front first."""
    if not want:
        return []
    cells = site.cells_near(name, STAND_REACH)
    if not len(cells):
        return []
    b = obj.box
    front = np.asarray(b.center[:2], float) + np.asarray(b.front, float) * (b.size[1] / 2 + 0.35)
    order = np.argsort(np.linalg.norm(cells - front, axis=1), kind="stable")
    picked: list[np.ndarray] = []
    for k in order:
        p = cells[k]
        if all(np.linalg.norm(p - q) >= STAND_SPACING for q in picked):
            picked.append(p)
            if len(picked) >= min(want, MAX_STAND_POINTS):
                break
    centre = np.asarray(b.center[:2], float)
    out = []
    for p in picked:
        yaw = float(np.arctan2(*(centre - p)[::-1]))
        out.append({"position": [round(float(p[0]), 4), round(float(p[1]), 4)], "yaw": round(yaw, 4)})
    return out


def _one_per_hip(spots: list) -> list:
    """The first of the sitting spots that share a hip (a long sofa's two facings, where both
    have floor): one person sits there."""
    out: list = []
    for s in spots:
        if all(abs(s.position[0] - t.position[0]) + abs(s.position[1] - t.position[1]) > 0.05 for t in out):
            out.append(s)
    return out


def _seat_spots(site, name: str) -> tuple[list, list]:
    """Sitting and lying spots of an object that a person can get to: feet on floor (the site's
    filter), a sitting point within a step of free floor, a bed's side by free floor; each one animate
    can step out of (the step_out place keeps)."""
    from .placement.site import step_out

    spots = site.spots(name)
    sit, lie = spots["sitting"], spots["lying"]
    if sit:
        hips = np.array([s.position[:2] for s in sit])
        sit = _one_per_hip([s for s, d in zip(sit, site.floor_penalty(hips)) if d <= APPROACH])
        sit = [s for s in sit if step_out(site.walk_grid(), s.position[:2], s.yaw, name) is not None]
    if lie and not len(site.cells_near(name, BED_SIDE)):
        lie = []
    lie = [s for s in lie if step_out(site.walk_grid(), s.position[:2], None, name) is not None]
    return sit, lie  # (only spots animate can step out of, as place keeps: the same step_out)


def _use(site, obj, u, place_kb) -> dict:
    """One use of affordances.json's object entry; a use done standing at the object that place
    cannot serve anywhere on the free floor (no cell within its verb's D, on its front side where
    the verb wants the front: a coffee machine facing a wall) says ``"in_reach": false``."""
    out = {"verb": u.verb, "pose": u.pose}
    if u.pose != "standing" or u.target != "object" or place_kb is None:
        return out
    cs = place_kb.lookup(u.verb, "object").set
    if cs.D is None and not cs.front:
        return out
    k = site.index[obj.name]
    cells = site.cells_near(obj.name, (cs.D if cs.D is not None else STAND_REACH) + site.body_radius + 0.05)
    ok = np.ones(len(cells), bool)
    if cs.front and len(cells):
        v = cells - _nearest_on(site, cells, k)
        ok = (v @ site.front[k]) > FRONT_COS * np.hypot(v[:, 0], v[:, 1])
    if not ok.any():
        out["in_reach"] = False
    return out


def _entry(site, obj, entry, blocks: bool, place_kb=None) -> dict:
    """One object's entry of affordances.json."""
    seat = entry is not None and bool(entry.sit or entry.sit_width or entry.lie or entry.lie_width)
    sit, lie = _seat_spots(site, obj.name) if seat else ([], [])  # (the seat estimator only where one sits or lies)
    out: dict = {"category": obj.category, "kind": entry.name if entry else None, "blocks": blocks}
    out["uses"] = [_use(site, obj, u, place_kb) for u in entry.uses] if entry else []
    if entry is not None:
        n_sit = _capacity(entry.sit, entry.sit_width, len(sit))
        n_lie = _capacity(entry.lie, entry.lie_width, len(lie))
        n_stand = entry.stand_capacity(obj.box.size)
    else:
        n_sit = n_lie = n_stand = 0
    out["sit"] = {"capacity": n_sit, "points": _points(sit)}
    out["lie"] = {"capacity": n_lie, "points": _points(lie)}
    out["stand"] = {"capacity": n_stand, "points": _stand_points(site, obj.name, obj, n_stand)}
    return out


def use_reach(entry, place_kb) -> float:
    """How near a seated user's body comes to an object used from a seat (a table, a desk, a
    counter): the least of place's distances (D_seated, else D) over the verbs its knowledge-base
    entry uses from a seat at it with it as the target, else its ``reach``."""
    ds = []
    for u in entry.uses:
        if u.from_seat and u.target == "object":
            cs = place_kb.lookup(u.verb, "object").set
            d = cs.D_seated if cs.D_seated is not None else cs.D
            ds.append(entry.reach if d is None else d)
    return min(ds) if ds else entry.reach


def _reach_from(site, obj, D: float, seats: tuple) -> dict:
    """Per seat of ``seats`` (:func:`_sit_points` of affordances.json's entries), the indices of
    its sitting points from which ``obj`` is in place's reach: the seated body (``SEATED_RADIUS``)
    within ``D`` of its footprint, the head turned to it by no more than ``HEAD_TURN``."""
    owner, index, xy, yaw = seats
    k = site.index[obj.name]
    out: dict[str, list[int]] = {}
    if not len(xy):
        return out
    gap = site.box_distance(xy, np.full(len(xy), k)) - SEATED_RADIUS
    near = _nearest_on(site, xy, k) - xy
    off = np.abs((np.arctan2(near[:, 1], near[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi)
    ok = (gap <= D) & ((np.hypot(near[:, 0], near[:, 1]) < 1e-6) | (off <= HEAD_TURN))
    for i in np.flatnonzero(ok):
        if owner[i] != obj.name:
            out.setdefault(owner[i], []).append(int(index[i]))
    return out


def _sit_points(objects: dict) -> tuple:
    """Every sitting point of affordances.json's entries: (owner names, index in its owner's
    points, positions (N, 2), yaws (N,)), in the entries' order."""
    owner, index, xy, yaw = [], [], [], []
    for name, e in objects.items():
        for i, p in enumerate(e["sit"]["points"]):
            owner.append(name)
            index.append(i)
            xy.append(p["position"][:2])
            yaw.append(p["yaw"])
    return owner, index, np.array(xy, float).reshape(-1, 2), np.array(yaw, float)


def _nearest_on(site, xy: np.ndarray, k: int) -> np.ndarray:
    """The nearest point of object ``k``'s footprint to each point (N, 2)."""
    d = xy - site.center[k]
    lx = np.clip(d @ site.right[k], -site.half[k, 0], site.half[k, 0])
    ly = np.clip(d @ site.front[k], -site.half[k, 1], site.half[k, 1])
    return site.center[k] + lx[:, None] * site.right[k] + ly[:, None] * site.front[k]


def compute(scene, activity_kb, place_kb, body_radius: float = 0.22, resolution: float = 0.05) -> dict:
    """affordances.json for a loaded scene, from the activity knowledge base (uses, fixed
    capacities) and the interaction table's seat specs (where people sit and lie)."""
    from .activity.world import shape_entry
    from .floorplan import OVERHEAD_CLEARANCE
    from .placement.site import Site
    from .placement.sitting import GeometricSeats

    site = Site(scene, GeometricSeats(place_kb), body_radius, resolution)
    objects, entries = {}, {}
    for o in sorted(scene.objects, key=lambda o: o.id):
        entry = entries[o.name] = activity_kb.category(o.category) or shape_entry(activity_kb, o.box)
        objects[o.name] = _entry(site, o, entry, bool(o.box.bottom < OVERHEAD_CLEARANCE), place_kb)
    seats = _sit_points(objects)  # (every seat's points first: then who reaches what)
    for o in sorted(scene.objects, key=lambda o: o.id):
        e = entries[o.name]
        if e is not None and e.reach > 0 and not e.watch and not objects[o.name]["sit"]["capacity"]:
            D = use_reach(e, place_kb)
            objects[o.name]["reach"] = {"D": D, "from": _reach_from(site, o, D, seats)}
    return {"schema": SCHEMA, "objects": objects}


class Affordances:
    """The answers of affordances.json: capacity and points per object and pose."""

    def __init__(self, data: dict):
        self.data = data
        self.objects: dict = data.get("objects", {})

    def capacity(self, name: str, pose: str) -> int:
        """How many people take ``pose`` at object ``name`` at once (0 for an object not listed)."""
        e = self.objects.get(name)
        return int(e[POSE_KEYS[pose]]["capacity"]) if e else 0

    def capacities(self, name: str) -> tuple[int, int, int] | None:
        """(sit, lie, stand) capacities of ``name``, None for an object not listed."""
        e = self.objects.get(name)
        return (
            (self.capacity(name, "sitting"), self.capacity(name, "lying"), self.capacity(name, "standing"))
            if e
            else None
        )

    def spots(self, name: str, pose: str) -> list:
        """The sitting or lying points of ``name`` as :class:`vgact.placement.sitting.Spot`."""
        from .placement.sitting import Spot

        e = self.objects.get(name)
        return [Spot.from_json(p) for p in e[POSE_KEYS[pose]]["points"]] if e else []

    def reach_from(self, name: str) -> dict[str, list[int]] | None:
        """For an object used from a seat (a table, a desk): seat -> the indices of its sitting
        points from which it is in place's reach; None where affordances.json says nothing of it."""
        e = self.objects.get(name)
        r = e.get("reach") if e else None
        return None if r is None else {s: list(ix) for s, ix in r["from"].items()}

    def out_of_reach(self, name: str) -> set[str]:
        """The verbs done standing at ``name`` that place cannot serve on this floor (``in_reach`` false)."""
        e = self.objects.get(name)
        return {u["verb"] for u in e.get("uses", []) if u.get("in_reach") is False} if e else set()

    def blocks(self, name: str) -> bool:
        """Whether ``name`` blocks walking."""
        e = self.objects.get(name)
        return bool(e and e.get("blocks"))


def read(path: Path) -> Affordances:
    """affordances.json at ``path``, validated."""
    from . import io

    return Affordances(io.read_json(path, "affordances"))


def of_work(work) -> Affordances | None:
    """The work dir's affordances.json (``work``: a Workdir), None where the activity stage has not written one."""
    if not work.affordances_json.exists():
        return None
    return Affordances(work.read(work.affordances_json, "affordances"))


def _kept_before(work) -> bool:
    """Whether the last activity run read a hand-edited affordances.json (kept until --force)."""
    from .errors import BadInput

    try:
        rec = work.ledger.entry(STAGE)
    except BadInput:
        return False
    return rec is not None and work.rel(work.affordances_json) in rec.get("inputs", {})


STAGE = "activity"
"""The stage that writes affordances.json (the first that reads the knowledge base)."""


def for_activity(work, kb, given: tuple, force: bool, log) -> tuple[Affordances, dict | None]:
    """The activity stage's affordances: the hand-edited affordances.json where there is one
    (kept until --force), else computed from the scene, ``kb`` and the interaction table with the
    packs ``given``. Returns them and the data to write (None: the kept file is an input)."""
    from .placement import knowledge as place_kb
    from .scene import load_scene

    rel = work.rel(work.affordances_json)
    there = work.affordances_json.exists()
    if there and not force and (rel in work.ledger.edited_outputs(STAGE) or _kept_before(work)):
        log(f"activity: using the hand-edited {work.affordances_json} (pass --force to compute it anew)")
        return Affordances(work.read(work.affordances_json, "affordances")), None
    scene = load_scene(work.require(work.scene_json), check_meshes=False)
    data = compute(scene, kb, place_kb.load(None, given))
    return Affordances(data), data


def write(work, data: dict | None) -> tuple[list[Path], list[Path]]:
    """Write affordances.json's ``data`` (None: the hand-edited file is kept); return the
    activity stage's (inputs, outputs) for its ledger entry: the file is one or the other."""
    from . import io

    if data is None:
        return [work.affordances_json], []
    io.write_json(work.affordances_json, data, "affordances")
    return [], [work.affordances_json]
