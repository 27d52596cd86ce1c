"""From keyframe states to timelines: the moves between keyframes and their timing.

Between keyframe k and k+1 a character

* that stays put (same pose, within ``min_move``) turns on the spot (``turn``; ``settle`` when
  seated or lying: a head turn, a new facing on the seat) if its facing or head changes, else
  just keeps its clip going;
* that changes pose on the same piece of furniture (sits up in bed, lies down on the sofa it
  sits on) does so directly (``lie_down``, ``sit_up``), and one that moves less than 0.8 m along
  it slides over (``shift``);
* otherwise stands up (``stand_up``, or ``get_up`` from lying) to the step-out point in front of
  its seat, walks the collision-free path (``walk``) to where it stands next — or to the
  step-out point of its next seat — and sits or lies down there (``sit_down``, ``lie_down``).

Durations: walks take their length over the character's speed (``speed`` times a factor within
``speed_spread`` fixed by the character's id: people do not all walk alike); the other moves
their configured times. The walks of one transition are then scheduled together
(:mod:`vgact.animation.crowd`): waits keep every two walkers ``separation`` apart.
Times are kept in integer milliseconds while building, so that every segment starts exactly
where the previous one ends and all characters meet each keyframe at the same instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import BadInput
from . import absent
from . import mannequin as mq
from .clips import ClipTable
from .crowd import Scheduler, speed_factor, unseen_waits
from .paths import Route, WalkGrid, polyline_length
from .timeline import KeyState, Segment, Timeline, endpoint, wrap


@dataclass(frozen=True)
class Timing:
    speed: float = 1.2
    hold: float = 4.0
    min_gap: float = 1.0
    stand_up: float = 1.2
    sit_down: float = 1.2
    lie_down: float = 2.0
    get_up: float = 2.0
    turn: float = 0.6
    min_move: float = 0.05
    speed_spread: float = 0.08
    separation: float = 0.5
    still_reach: bool = True  # walks go round characters standing, sitting or lying still


@dataclass
class Move:
    move: str
    duration: float
    begin: mq.Pose
    finish: mq.Pose
    src: dict
    dst: dict
    route: object = None
    via: tuple = ()  # poses passed through (risen in front of the seat; sitting on the bed's edge)
    via_at: tuple = ()  # when, as fractions of the move (empty: evenly spaced)


EXIT_APART = 0.5  # metres between two seats' exit points in one transition (one steps out beside the other)
SLIDE = 0.8  # metres a seated or lying character shifts along its furniture without getting up
RISE_CLEARANCE = (0.15, 0.1, 0.05)  # metres of free floor around the feet where a sitter rises, tried in turn
RISE_TRIES = 12  # free spots tried per clearance, nearest first
EDGE = 0.4  # metres from the feet back to where one sits on a bed's edge before lying down


def perch(xy, yaw: float) -> mq.Pose:
    """Half risen over the feet at ``xy``, between sitting and standing: knees bent, the hips
    back, the body leaning forward over the feet (how people stand up from a seat and lower onto it)."""
    h, k = 1.1, 1.6  # hip and knee flexion
    px = -(mq.THIGH * math.sin(h) + mq.SHIN * math.sin(h - k))  # the feet right under the anchor
    pz = mq.SOLE + mq.THIGH * math.cos(h) + mq.SHIN * math.cos(h - k)
    return mq.Pose(
        (float(xy[0]), float(xy[1]), 0.0),
        yaw,
        pelvis=(px, 0.0, pz),
        lean=0.6,
        head_pitch=-0.35,
        hips=(h, h),
        knees=(k, k),
        arms=mq.Arms((0.5, 0.5), (0.12, 0.12), (0.5, 0.5)),
    )


def seat_via(seated: KeyState, rise_xy: np.ndarray, exit_xy: np.ndarray) -> tuple[tuple, tuple]:
    """The poses between sitting and standing at ``exit_xy`` (and their times): the feet set at
    ``rise_xy`` (free floor just off the seat, clear of the table), half risen over them, standing
    up there with the back to the seat, then a step and a turn to the exit. Sitting down is the
    same path backwards: step in front of the seat, turn the back to it, lower."""
    d = np.asarray(rise_xy, float) - seated.position[:2]
    yaw = seated.body_yaw
    out = math.atan2(d[1], d[0]) if np.linalg.norm(d) > 1e-6 else yaw
    stand = mq.standing((float(rise_xy[0]), float(rise_xy[1]), 0.0), yaw)
    if abs(wrap(out - yaw)) > math.pi / 4:
        # the front is blocked (a chair pushed under a table): turn on the seat towards the
        # free side first, the knees sweeping under the top rather than rising into it
        swivel = replace(seated.mannequin(), yaw=out, head_yaw=0.0)
        return (swivel, perch(rise_xy, out), replace(stand, yaw=out)), (0.3, 0.55, 0.8)
    poses = (perch(rise_xy, yaw), stand)
    if float(np.linalg.norm(np.asarray(exit_xy) - rise_xy)) < 0.05:
        return poses, (0.5, 0.85)
    return poses, (0.4, 0.7)


def bed_via(lying: KeyState, rise_xy: np.ndarray, exit_xy: np.ndarray) -> tuple[tuple, tuple]:
    """The poses between lying and standing at ``exit_xy``: sitting up in bed (the legs still
    along it), turning on the bed to sit on its edge facing out towards ``rise_xy`` (the legs swing
    over the mattress, not through it), half risen over the feet there, standing. Lying down is
    the same path backwards."""
    p = lying.position
    d = np.asarray(rise_xy, float) - p[:2]
    n = float(np.linalg.norm(d))
    if n < 1e-6:
        return (), ()
    yaw = math.atan2(d[1], d[0])
    edge = p[:2] + d / n * max(0.0, n - EDGE)
    surface = float(p[2])  # a lying character's anchor is on the mattress, its hips LIE_LIFT above
    # the root keeps the lying heading and the turns on the bed go into the pelvis (about the
    # vertical): the body sits up about its hips and turns on the spot, never twisting through the bed
    turned = lambda a: tuple(float(v) for v in mq.quat_xyzw(mq.rot_z(a)))  # noqa: E731
    up = mq.Pose(
        (float(p[0]), float(p[1]), surface),
        lying.body_yaw,
        pelvis=(0.0, 0.0, mq.LIE_LIFT + 0.03),
        tilt=turned(math.pi),
        lean=-0.1,
        hips=(1.5, 1.5),
        knees=(0.05, 0.05),
        arms=mq.ARM_POSES["lap"],
    )
    sit = replace(
        mq.sitting((float(edge[0]), float(edge[1]), surface), lying.body_yaw), tilt=turned(wrap(yaw - lying.body_yaw))
    )
    poses = (up, sit, perch(rise_xy, yaw), mq.standing((float(rise_xy[0]), float(rise_xy[1]), 0.0), yaw))
    return poses, (0.3, 0.55, 0.72, 0.86)


STILL_REACH = (
    0.3  # metres a walker's centre keeps from a still body's footprint (its centre line, a seated one's thighs)
)


def footprint(s: KeyState) -> tuple[np.ndarray, np.ndarray]:
    """The floor a still body takes, as a segment (xy): a point for one standing or lying (a bed is
    furniture already), the thighs for one seated (the knees reach forward of the seat)."""
    a = np.asarray(s.position, float)[:2]
    if s.pose != "sitting":
        return a, a
    return a, a + mq.THIGH * np.array([math.cos(s.body_yaw), math.sin(s.body_yaw)])


def _to_segments(p: np.ndarray, segments: list) -> np.ndarray:
    """Distances (T, M) from points (T, 2) to segments (a, b, ...)."""
    a = np.array([s[0] for s in segments], float).reshape(-1, 2)
    ab = np.array([s[1] for s in segments], float).reshape(-1, 2) - a
    ap = p[:, None, :] - a[None]
    u = np.clip(np.einsum("tmj,mj->tm", ap, ab) / np.maximum(np.einsum("mj,mj->m", ab, ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(ap - u[:, :, None] * ab[None], axis=2)


def passes_near(pts: np.ndarray, segments: list, reach: float, step: float = 0.05) -> bool:
    """Whether the polyline ``pts`` comes within ``reach`` of any segment (a, b)."""
    pts = np.asarray(pts, float)
    if len(pts) < 2 or not segments:
        return False
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    n = np.maximum(2, np.ceil(d / step).astype(int) + 1)
    p = np.concatenate([pts[i] + (pts[i + 1] - pts[i]) * np.linspace(0, 1, n[i])[:, None] for i in range(len(d))])
    return bool((_to_segments(p, segments) < reach).any())


def _nearest(pts: np.ndarray, segments: list, reach: float, step: float = 0.05):
    """The first point along ``pts`` within ``reach`` of a segment: (polyline leg, the point, the
    footprint's nearest point), or None."""
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    n = np.maximum(2, np.ceil(d / step).astype(int) + 1)
    leg = np.repeat(np.arange(len(d)), n)
    p = np.concatenate([pts[i] + (pts[i + 1] - pts[i]) * np.linspace(0, 1, n[i])[:, None] for i in range(len(d))])
    dist = _to_segments(p, segments)
    close = np.flatnonzero(dist.min(axis=1) < reach)
    if not len(close):
        return None
    k = int(close[0])
    j = int(np.argmin(dist[k]))
    a, b = np.asarray(segments[j][0], float), np.asarray(segments[j][1], float)
    ab = b - a
    u = float(np.clip((p[k] - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return int(leg[k]), p[k], a + u * ab


def detour(grid, route, segments: list, reach: float, rounds: int = 4) -> np.ndarray | None:
    """``route``'s waypoints with one set beside each footprint it passes within ``reach`` of (square
    to the walk, on the side it passes, else the other), where straight steps over the walk grid (half its clearance,
    else its tightest level, the bare floor from an end off it) reach it; None when some footprint
    cannot be passed so."""
    pts = np.asarray(route.waypoints, float)
    # the tightest level: a squeeze past one standing in a narrow lane
    masks = (grid.walkable(max(route.clearance / 2, 1e-3)), grid.walkable(grid.levels()[-1]))

    def ok(a, b) -> bool:
        m = next((m for m in masks if m[grid.cell(a)] and m[grid.cell(b)]), grid.floor)
        return grid.clear_line(a, b, m) or (
            m is masks[0] and masks[1][grid.cell(a)] and grid.clear_line(a, b, masks[1])
        )

    for _ in range(rounds):
        hit = _nearest(pts, segments, reach)
        if hit is None:
            return pts
        i, p, c = hit
        leg = pts[i + 1] - pts[i]
        u = leg / max(float(np.linalg.norm(leg)), 1e-9)
        side = np.array([-u[1], u[0]])
        away = p - c
        away = away - (away @ u) * u  # square to the walk: the side it passes on (not back along it)
        first = away / np.linalg.norm(away) if np.linalg.norm(away) > 1e-6 else side
        found = _beside(grid, pts, i, c, first, reach, ok, masks[1])
        if found is None:
            return None
        pts = found
    return pts if _nearest(pts, segments, reach) is None else None


def _beside(
    grid, pts: np.ndarray, i: int, c: np.ndarray, first: np.ndarray, reach: float, ok, stand: np.ndarray
) -> np.ndarray | None:
    """``pts`` with a waypoint beside the body point ``c`` that leg ``i`` passes too near: a corner
    of the walk within ``reach`` of it moved off (a waypoint set between two would still pass the
    corner), else one set into the leg; ``first`` the side tried first. A waypoint on ``stand``
    (the walk grid's tightest level) first, bare floor only where none is: one on the bare floor at
    a bar's corner squeezes between the corner and the bartender's next spot, which no timing keeps
    clear (nor a walker's body clear of the corner), where round the bartender on the walkable floor
    it is."""
    inner = np.arange(1, len(pts) - 1)
    gap = np.linalg.norm(pts[inner] - c, axis=1) if len(inner) else np.zeros(0)
    j = int(inner[np.argmin(gap)]) if len(inner) and gap.min() < reach else None
    offs = (reach + 0.15, reach + 0.3, reach + 0.06)
    for free in (lambda q: bool(stand[grid.cell(q)]), grid.on_floor):
        if j is not None:
            corner = (pts[j] - c) / max(float(np.linalg.norm(pts[j] - c)), 1e-9)
            for off in offs:
                for d in (corner, first, -first):
                    q = np.round(c + d * off, 4)
                    if free(q) and ok(pts[j - 1], q) and ok(q, pts[j + 1]):
                        return np.vstack([pts[:j], q, pts[j + 1 :]])
        for off in offs:
            for d in (first, -first):
                q = np.round(c + d * off, 4)
                if free(q) and ok(pts[i], q) and ok(q, pts[i + 1]):
                    return np.vstack([pts[: i + 1], q, pts[i + 1 :]])
    return None


def bodies_for(keys: dict[str, list[KeyState]], k: int, min_move: float) -> dict[str, list[tuple]]:
    """Per character, the bodies of everyone else in the scene at keyframe ``k`` or ``k + 1``, as
    (a, b, still): its footprint and whether it stays put through the transition."""
    mine = {}
    for c, ks in keys.items():
        x, y = ks[k], ks[k + 1]
        still = x.pose == y.pose and float(np.linalg.norm(x.position - y.position)) < min_move
        got = [(*footprint(s), still) for s in ((x,) if still else (x, y)) if not s.absent]
        mine[c] = got
    return {c: [b for o, bs in mine.items() if o != c for b in bs] for c in keys}


def _seat_key(s: KeyState) -> tuple:
    """What a seated or lying state's exit and rise points depend on (not who sits there, nor when)."""
    return (np.asarray(s.position, float).tobytes(), s.pose, float(s.body_yaw), s.reference)


def _ms(seconds: float) -> int:
    return max(1, int(round(seconds * 1000)))


def _angle(a: float, b: float) -> float:
    return abs(wrap(b - a))


class Planner:
    """Plans every character's moves on one walk grid, with one clip table and one timing."""

    def __init__(self, grid: WalkGrid, table: ClipTable, timing: Timing):
        self.grid = grid
        self.table = table
        self.timing = timing
        self._exits: dict[tuple, np.ndarray] = {}
        self._furniture = None  # convex pieces of the scene's objects, for where a sitter rises
        self._around = None  # (the still bodies, the walk grid with them as obstacles) of the last transition
        self.taken: dict[tuple, np.ndarray] = {}  # the seats' exit points in the transition being planned
        self.bodies: list = []  # the others' bodies (footprints) in the transition being planned
        self._bodies: dict[str, list] = {}  # per character, its ``bodies`` in the transition being planned

    def speed_of(self, character: str) -> float:
        """This character's walking speed (m/s)."""
        return self.timing.speed * speed_factor(character, self.timing.speed_spread)

    def walk_time(self, character: str, length: float) -> float:
        return max(length / self.speed_of(character), 0.2)

    def exit_point(self, character: str, s: KeyState) -> np.ndarray:
        """Where a seated or lying character stands when it gets up (and before it sits down): the
        seat's own step-out point, or, where another seat's in this transition is that near
        (two chairs side by side), the next free one beside it."""
        key = _seat_key(s)
        if not self.timing.still_reach:
            return self._exit(character, s)
        if key in self.taken:
            return self.taken[key]
        p = self._exit(character, s)
        others = [(a, b) for a, b, _ in self.bodies]
        if self._crowded(p, others):
            own = self.grid.seat_objects(s.position[:2], s.reference)
            facing = s.body_yaw if s.pose == "sitting" else None
            for q in self.grid.step_outs(s.position[:2], facing, own, self.grid.clearance, 1.5, 80):
                if not self._crowded(q, others):
                    p = np.asarray(q, float)
                    break
        self.taken[key] = p
        return p

    def _crowded(self, p: np.ndarray, others: list) -> bool:
        """Whether an exit point ``p`` is nearer than EXIT_APART to another seat's exit in this
        transition, or nearer than STILL_REACH plus a step to another's body (one standing beside
        the seat, a neighbour's knees): one who stands up there would step into them."""
        if any(float(np.linalg.norm(p - q)) < EXIT_APART for q in self.taken.values()):
            return True
        return bool(others) and float(_to_segments(np.asarray(p, float)[None], others).min()) < STILL_REACH + 0.15

    def _exit(self, character: str, s: KeyState) -> np.ndarray:
        key = _seat_key(s)  # a function of the seat state alone: the same seat at later keyframes repeats it
        if key not in self._exits:
            own = self.grid.seat_objects(s.position[:2], s.reference)
            facing = s.body_yaw if s.pose == "sitting" else None
            p = None
            for level in self.grid.levels():
                p = self.grid.step_out(s.position[:2], facing=facing, own=own, clearance=level)
                if p is not None:
                    break
            if p is None:
                raise BadInput(
                    f"{character} at keyframe {s.keyframe}: no free floor to step out to from "
                    f"{s.reference} at ({s.position[0]:.2f}, {s.position[1]:.2f}) — check placement.json, "
                    "or lower [animate] clearance"
                )
            self._exits[key] = np.asarray(p, float)
        return self._exits[key]

    def rise_point(self, character: str, s: KeyState) -> np.ndarray:
        """Where a sitter's (or a lying character's) feet are when it rises: free floor a straight
        step from its seat (in front of it for a sitter), the nearest where the half-risen and the
        standing body stay out of the furniture around (a chair pushed under a table: beside it)."""
        key = _seat_key(s) + ("rise",)
        if key not in self._exits:
            self._exits[key] = self._rise(character, s)
        return self._exits[key]

    def _rise(self, character: str, s: KeyState) -> np.ndarray:
        from .clearance import Furniture

        if self._furniture is None:
            self._furniture = Furniture(self.grid.scene)
        own = self.grid.seat_objects(s.position[:2], s.reference)
        facing = s.body_yaw if s.pose == "sitting" else None
        exit_xy = self._exit(character, s)
        best, best_share = None, math.inf
        for level in RISE_CLEARANCE:
            found = self.grid.step_outs(s.position[:2], facing, own, min(level, self.grid.clearance), 1.2, RISE_TRIES)
            # on the exit's side of the seat (a step to the exit over free floor), nearest first
            found = [p for p in found if self.grid.clear_step(p, exit_xy)]
            found.sort(key=lambda p: float(np.linalg.norm(p - s.position[:2]) + np.linalg.norm(p - exit_xy)))
            for p in found:
                yaw = facing if facing is not None else math.atan2(p[1] - s.position[1], p[0] - s.position[0])
                near = self._furniture.near(p[None], 0.6)
                share = max(
                    self._furniture.share(perch(p, yaw), near),
                    self._furniture.share(mq.standing((p[0], p[1], 0.0), yaw), near),
                )
                if share < best_share - 1e-9:
                    best, best_share = np.asarray(p, float), share
                if share <= 0.002:
                    return best
        return best if best is not None else self._exit(character, s)

    def _via(self, character: str, s: KeyState, exit_xy: np.ndarray) -> tuple[tuple, tuple]:
        rise = self.rise_point(character, s)
        return seat_via(s, rise, exit_xy) if s.pose == "sitting" else bed_via(s, rise, exit_xy)

    def _rise_time(self, character: str, s: KeyState, exit_xy: np.ndarray) -> float:
        """A stand-up's (get-up's) seconds: the configured time, and the step from the feet to the exit."""
        # from lying, sitting up and turning on the bed to its edge come first: a turn's time more
        base = self.timing.stand_up if s.pose == "sitting" else self.timing.get_up + 2 * self.timing.turn
        rise = self.rise_point(character, s)
        step = float(np.linalg.norm(exit_xy - rise))
        aside = max(0.0, float(np.linalg.norm(rise - s.position[:2])) - 0.3)  # feet set further off than a sitter's
        return (
            base
            + 3 * aside / self.speed_of(character)
            + (step / self.speed_of(character) + self.timing.turn / 2 if step >= 0.05 else 0.0)
        )

    def around(self, route, start, goal, bodies) -> object:
        """``route``, or one that keeps ``STILL_REACH`` from the bodies it passes nearer (footprints
        (a, b, still) of characters there at either keyframe): first the same walk with a waypoint
        set beside each body it passes (both sides, a little further each try), else a search on
        the grid with those bodies as obstacles, else with the bodies still through the
        transition alone (one grid per transition); the plain route where none keeps clear or
        where going round is far longer. A body within ``STILL_REACH`` of the walk's own start or
        goal is let be (no way round it: timing keeps clear of it); one a little further off, a
        neighbour at a counter, is gone round: one steps up to one's spot from the front."""
        near = lambda p, fps: passes_near(p, fps, STILL_REACH)  # noqa: E731
        ends = np.array([start, goal], float)
        gap = _to_segments(ends, bodies).min(axis=0) if bodies else np.zeros(0)
        fps = [(a, b) for (a, b, _), d in zip(bodies, gap) if d >= STILL_REACH]
        if not fps or not near(route.waypoints, fps):
            return route
        longest = 1.6 * route.length + 2.0
        pts = detour(self.grid, route, fps, STILL_REACH)
        if pts is not None and polyline_length(pts) <= longest:
            return Route(pts, polyline_length(pts), route.clearance)
        radius = STILL_REACH + self.grid.resolution * 0.8
        # on the grid, a body whose blocked disc would cover the walk's own start or goal is let be too
        block = [(a, b, st) for (a, b, st), d in zip(bodies, gap) if d >= radius]
        for group in ([(a, b) for a, b, _ in block], [(a, b) for a, b, st in block if st]):
            if not group or not near(route.waypoints, group):
                continue
            other = self._grid_round(start, goal, group)
            if other is not None and other.length <= longest:
                return other
        return route

    def _grid_round(self, start, goal, group: list):
        """A walk from ``start`` to ``goal`` on the walk grid with the footprints ``group`` as
        obstacles (the last such grid kept: a transition asks for the same bodies again), or None."""
        radius = STILL_REACH + self.grid.resolution * 0.8
        key = tuple(np.asarray(v, float).tobytes() for f in group for v in f)
        if self._around is None or self._around[0] != key:
            self._around = (key, self.grid.around(group, radius))
        return self._around[1].route(start, goal)

    def reroute(self, character: str, moves: list[Move], avoid: list) -> list[list[Move]]:
        """``moves`` with their walk sent round the still bodies ``avoid`` (footprints a-b) that the
        crowd's timing cannot keep it clear of (one standing in a narrow lane all the while), each
        way tried in turn: the walk with a waypoint beside each; another way on the grid with them
        and the bodies that stay put through the transition as obstacles; another with them alone
        (by another lane), beside the bodies that stay put where it passes them. Only ways that
        keep ``STILL_REACH`` from ``avoid`` and from those that stay put (the crowd's timing looks at
        walkers alone) and are not far longer; none where none does."""
        i = next((i for i, m in enumerate(moves) if m.move == "walk"), None)
        if i is None:
            return []
        m = moves[i]
        pts = np.asarray(m.route.waypoints, float)
        ends = np.array([pts[0], pts[-1]])
        radius = STILL_REACH + self.grid.resolution * 0.8
        gap = _to_segments(ends, avoid).min(axis=0)
        fps = [f for f, d in zip(avoid, gap) if d >= STILL_REACH]
        if not fps:
            return []
        block = [f for f, d in zip(avoid, gap) if d >= radius]
        stay = [(a, b) for a, b, st in self._bodies.get(character, ()) if st]
        near = _to_segments(ends, stay).min(axis=0) if stay else np.zeros(0)
        beside = [f for f, d in zip(stay, near) if d >= STILL_REACH]
        stay = [f for f, d in zip(stay, near) if d >= radius]
        longest = 1.6 * m.route.length + 2.0
        found = [detour(self.grid, m.route, fps, STILL_REACH)]
        for group in (block + stay, block):
            other = self._grid_round(ends[0], ends[1], group) if group else None
            if other is not None:
                found.append(other.waypoints)
                if beside and passes_near(other.waypoints, beside, STILL_REACH):
                    found.append(detour(self.grid, other, fps + beside, STILL_REACH))
        out, seen = [], set()
        for w in found:
            if (
                w is None
                or w.tobytes() in seen
                or polyline_length(w) > longest
                or passes_near(w, fps + beside, STILL_REACH)
            ):
                continue
            seen.add(w.tobytes())
            route = Route(np.asarray(w, float), polyline_length(w), m.route.clearance)
            walk = replace(m, duration=self.walk_time(character, route.length), route=route)
            out.append(moves[:i] + [walk] + moves[i + 1 :])
        return out

    def moves(self, character: str, a: KeyState, b: KeyState, bodies=None) -> list[Move]:
        """The moves from keyframe state ``a`` to ``b``; a walk goes round ``bodies`` (others'
        footprints, see :meth:`around`) where it can."""
        t = self.timing
        self.bodies = list(bodies or ())
        self._bodies[character] = self.bodies
        pa, pb = a.mannequin(), b.mannequin()
        dist = float(np.linalg.norm(b.position[:2] - a.position[:2]))
        here = self._in_place(character, a, b, pa, pb, dist)
        if here is not None:
            return here
        out: list[Move] = []
        cur = pa
        if a.pose != "standing":
            rise, start, cur = self._stand_up(character, a, cur)
            out.append(rise)
        else:
            start = a.position[:2]
        if b.pose != "standing":
            f = self.exit_point(character, b)
            d = b.position[:2] - f
            yaw = b.body_yaw if b.pose == "sitting" or np.linalg.norm(d) < 0.1 else math.atan2(d[1], d[0])
            goal_pose = mq.standing((f[0], f[1], 0.0), yaw)
            goal = f
        else:
            goal_pose, goal = pb, b.position[:2]
        route = self.grid.require_route(start, goal, f"{character} (keyframe {a.keyframe} to {b.keyframe})")
        route = self.around(route, start, goal, bodies or ())
        if route.length > 0.02:
            out.append(
                Move(
                    "walk",
                    self.walk_time(character, route.length),
                    cur,
                    goal_pose,
                    endpoint("standing", cur.anchor, cur.yaw),
                    endpoint("standing", goal_pose.anchor, goal_pose.yaw),
                    route,
                )
            )
        elif b.pose == "standing":
            out.append(
                Move(
                    "turn",
                    t.turn,
                    cur,
                    goal_pose,
                    endpoint("standing", cur.anchor, cur.yaw),
                    endpoint("standing", goal_pose.anchor, goal_pose.yaw),
                )
            )
        if b.pose != "standing":
            out.append(self._settle(character, b, pb, goal, goal_pose))
        return out

    def _in_place(self, character: str, a: KeyState, b: KeyState, pa, pb, dist: float) -> list[Move] | None:
        """The moves from ``a`` to ``b`` that need no walk (a turn, settling, sitting up or a shift on the same
        bed or sofa), or None where one stands up and walks."""
        t = self.timing
        if a.pose == b.pose and dist < t.min_move and abs(b.position[2] - a.position[2]) < t.min_move:
            if _angle(a.body_yaw, b.body_yaw) > 0.03 or _angle(a.head_yaw, b.head_yaw) > 0.03 or a.spec != b.spec:
                name = "turn" if a.pose == "standing" else "settle"
                return [
                    Move(
                        name,
                        t.turn,
                        pa,
                        pb,
                        endpoint(a.pose, a.position, a.body_yaw),
                        endpoint(b.pose, b.position, b.body_yaw),
                    )
                ]
            return []
        # on the same bed or sofa: sit up or lie down there; slide along it only a short way
        near = 2.0 if a.pose != b.pose else SLIDE
        if a.pose != "standing" and b.pose != "standing" and a.reference == b.reference and dist < near:
            name = {("sitting", "lying"): "lie_down", ("lying", "sitting"): "sit_up"}.get((a.pose, b.pose), "shift")
            dur = {"lie_down": t.lie_down, "sit_up": t.get_up}.get(
                name, max(t.turn, 2 * dist / self.speed_of(character))
            )
            return [
                Move(
                    name,
                    dur,
                    pa,
                    pb,
                    endpoint(a.pose, a.position, a.body_yaw),
                    endpoint(b.pose, b.position, b.body_yaw),
                )
            ]
        return None

    def _stand_up(self, character: str, a: KeyState, cur) -> tuple[Move, np.ndarray, mq.Pose]:
        """Standing up (or getting up) from ``a``: the move, the spot stood on, the standing pose."""
        e = self.exit_point(character, a)
        d = e - a.position[:2]
        yaw = math.atan2(d[1], d[0]) if np.linalg.norm(d) > 0.1 else a.body_yaw
        stand = mq.standing((e[0], e[1], 0.0), yaw)
        name = "stand_up" if a.pose == "sitting" else "get_up"
        via, via_at = self._via(character, a, e)
        rise = Move(
            name,
            self._rise_time(character, a, e),
            cur,
            stand,
            endpoint(a.pose, a.position, a.body_yaw),
            endpoint("standing", stand.anchor, yaw),
            via=via,
            via_at=via_at,
        )
        return rise, e, stand

    def _settle(self, character: str, b: KeyState, pb, goal, goal_pose) -> Move:
        """Sitting down (or lying down) into ``b`` from standing at ``goal`` in ``goal_pose``."""
        t = self.timing
        name = "sit_down" if b.pose == "sitting" else "lie_down"
        via, via_at = self._via(character, b, goal)
        rise_time = self._rise_time(character, b, goal)
        base = t.stand_up if b.pose == "sitting" else t.get_up + 2 * t.turn
        dur = (t.sit_down if b.pose == "sitting" else t.lie_down) + rise_time - base
        return Move(
            name,
            dur,
            goal_pose,
            pb,
            endpoint("standing", goal_pose.anchor, goal_pose.yaw),
            endpoint(b.pose, b.position, b.body_yaw),
            via=via[::-1],
            via_at=tuple(round(1.0 - u, 6) for u in via_at[::-1]),
        )


def build(
    characters: list[tuple[str, str]], keys: dict[str, list[KeyState]], planner: Planner, progress=None
) -> tuple[list[Timeline], list[dict], int]:
    """Timelines for every character, the keyframes' times, and the total duration (ms).

    ``keys[character]`` lists that character's states in keyframe order (every keyframe).
    """
    t = planner.timing
    ids = [c for c, _ in characters]
    n_key = len(keys[ids[0]])
    if t.still_reach:
        absent.spread(keys, planner.grid)
    plans: dict[str, list[list[Move]]] = {c: [] for c in ids}
    still = STILL_REACH + 0.1 if t.still_reach else 0.0
    crowd = Scheduler(t.separation, Move, planner.walk_time, still, planner.reroute if t.still_reach else None)
    for k in range(n_key - 1):
        step = {}
        bodies = bodies_for(keys, k, t.min_move) if t.still_reach else {}
        planner.taken, planner._bodies = {}, {}
        for c in ids:
            step[c] = planner.moves(c, keys[c][k], keys[c][k + 1], bodies.get(c))
            if progress:
                progress()
        ends = {c: (keys[c][k].absent, keys[c][k + 1].absent) for c in ids}
        step = crowd.schedule(step, ends) if t.separation > 0 else step
        for c in ids:
            plans[c].append(step[c])
    hold, gap = _ms(t.hold), _ms(t.min_gap)
    times = [0]
    for k in range(n_key - 1):
        need = max(sum(_ms(m.duration) for m in plans[c][k]) for c in ids)
        times.append(times[-1] + hold + max(gap, need))
    total = times[-1] + hold
    timelines = []
    for i, (c, role) in enumerate(characters):
        segs: list[Segment] = []
        for k in range(n_key):
            s = keys[c][k]
            pose = s.mannequin()
            moves = plans[c][k] if k < n_key - 1 else []
            durs = [_ms(m.duration) for m in moves]
            leave = (times[k + 1] if k < n_key - 1 else total) - sum(durs)
            segs.append(Segment(s.clip, "hold", s.keyframe, times[k] / 1000, leave / 1000, pose, pose, state=s))
            clock = leave
            unseen = unseen_waits(moves, s.absent, k < n_key - 1 and keys[c][k + 1].absent)
            for m, d, gone in zip(moves, durs, unseen):
                nxt = keys[c][k + 1].keyframe
                seg = Segment(
                    planner.table.move(m.move),
                    "move",
                    nxt,
                    clock / 1000,
                    (clock + d) / 1000,
                    m.begin,
                    m.finish,
                    move=m.move,
                    extra={"from": m.src, "to": m.dst, "via": m.via, "via_at": m.via_at},
                )
                if gone:
                    seg.extra["unseen"] = True
                if m.route is not None:
                    seg.waypoints = np.round(m.route.waypoints, 4)
                    seg.length = float(np.linalg.norm(np.diff(seg.waypoints, axis=0), axis=1).sum())
                    seg.extra["clearance"] = m.route.clearance
                segs.append(seg)
                clock += d
        timelines.append(Timeline(c, role, i, segs))
    keyframes = [
        {"index": keys[ids[0]][k].keyframe, "time": times[k] / 1000, "hold_end": (times[k] + hold) / 1000}
        for k in range(n_key)
    ]
    return timelines, keyframes, total
