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
from dataclasses import dataclass

import numpy as np

from ..errors import BadInput
from . import mannequin as mq
from .clips import ClipTable
from .crowd import Scheduler, speed_factor
from .paths import WalkGrid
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


SLIDE = 0.8  # metres a seated or lying character shifts along its furniture without getting up
RISE = 0.15  # metres in front of the sitting point where the feet are when a sitter stands up


def seat_via(seated: KeyState, exit_xy: np.ndarray) -> tuple:
    """The poses between sitting and standing at ``exit_xy``: risen in place (the feet where
    they were, facing the way the seat faces), then turned towards the step out. The body goes
    up and forward over its own feet before it steps aside or back, clear of seat and table."""
    f = np.array([math.cos(seated.body_yaw), math.sin(seated.body_yaw)])
    rise = seated.position[:2] + RISE * f
    risen = mq.standing((float(rise[0]), float(rise[1]), 0.0), seated.body_yaw)
    return (risen,)


def bed_via(lying: KeyState, exit_xy: np.ndarray) -> tuple:
    """The pose between lying and standing at ``exit_xy``: sitting on the edge of the bed (or
    sofa) nearest the exit, facing out, so the legs swing over the edge instead of through it."""
    p = lying.position
    d = np.asarray(exit_xy, float) - p[:2]
    n = float(np.linalg.norm(d))
    if n < 1e-6:
        return ()
    edge = p[:2] + d / n * max(0.0, min(0.45, n - 0.35))
    seat_z = float(p[2]) - mq.LIE_LIFT
    yaw = math.atan2(d[1], d[0])
    return (mq.sitting((float(edge[0]), float(edge[1]), seat_z), yaw),)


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
        self._exits: dict[tuple[str, int], np.ndarray] = {}

    def speed_of(self, character: str) -> float:
        """This character's walking speed (m/s)."""
        return self.timing.speed * speed_factor(character, self.timing.speed_spread)

    def walk_time(self, character: str, length: float) -> float:
        return max(length / self.speed_of(character), 0.2)

    def exit_point(self, character: str, s: KeyState) -> np.ndarray:
        """Where a seated or lying character stands when it gets up (and before it sits down)."""
        key = (character, s.keyframe)
        if key not in self._exits:
            own = self.grid.seat_objects(s.position[:2], s.reference)
            facing = s.body_yaw if s.pose == "sitting" else None
            p = None
            for level in self.grid.levels():
                p = self.grid.step_out(s.position[:2], facing=facing, own=own, clearance=level)
                if p is not None:
                    break
            if p is None:
                raise BadInput(f"{character} at keyframe {s.keyframe}: no free floor to step out to from "
                               f"{s.reference} at ({s.position[0]:.2f}, {s.position[1]:.2f}) — check placement.json, "
                               "or lower [animate] clearance")
            self._exits[key] = np.asarray(p, float)
        return self._exits[key]

    def moves(self, character: str, a: KeyState, b: KeyState) -> list[Move]:
        t = self.timing
        pa, pb = a.mannequin(), b.mannequin()
        dist = float(np.linalg.norm(b.position[:2] - a.position[:2]))
        if a.pose == b.pose and dist < t.min_move and abs(b.position[2] - a.position[2]) < t.min_move:
            if _angle(a.body_yaw, b.body_yaw) > 0.03 or _angle(a.head_yaw, b.head_yaw) > 0.03 or a.spec != b.spec:
                name = "turn" if a.pose == "standing" else "settle"
                return [Move(name, t.turn, pa, pb, endpoint(a.pose, a.position, a.body_yaw),
                             endpoint(b.pose, b.position, b.body_yaw))]
            return []
        # on the same bed or sofa: sit up or lie down there; slide along it only a short way
        near = 2.0 if a.pose != b.pose else SLIDE
        if a.pose != "standing" and b.pose != "standing" and a.reference == b.reference and dist < near:
            name = {("sitting", "lying"): "lie_down", ("lying", "sitting"): "sit_up"}.get((a.pose, b.pose), "shift")
            dur = {"lie_down": t.lie_down, "sit_up": t.get_up}.get(name, max(t.turn, 2 * dist / self.speed_of(character)))
            return [Move(name, dur, pa, pb, endpoint(a.pose, a.position, a.body_yaw),
                         endpoint(b.pose, b.position, b.body_yaw))]
        out: list[Move] = []
        cur = pa
        if a.pose != "standing":
            e = self.exit_point(character, a)
            d = e - a.position[:2]
            yaw = math.atan2(d[1], d[0]) if np.linalg.norm(d) > 0.1 else a.body_yaw
            stand = mq.standing((e[0], e[1], 0.0), yaw)
            name = "stand_up" if a.pose == "sitting" else "get_up"
            via = seat_via(a, e) if a.pose == "sitting" else bed_via(a, e)
            out.append(Move(name, t.stand_up if a.pose == "sitting" else t.get_up, cur, stand,
                            endpoint(a.pose, a.position, a.body_yaw), endpoint("standing", stand.anchor, yaw),
                            via=via, via_at=(0.6,) if a.pose == "sitting" else (0.7,)))
            start, cur = e, stand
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
        if route.length > 0.02:
            out.append(Move("walk", self.walk_time(character, route.length), cur, goal_pose,
                            endpoint("standing", cur.anchor, cur.yaw), endpoint("standing", goal_pose.anchor, goal_pose.yaw),
                            route))
        elif b.pose == "standing":
            out.append(Move("turn", t.turn, cur, goal_pose, endpoint("standing", cur.anchor, cur.yaw),
                            endpoint("standing", goal_pose.anchor, goal_pose.yaw)))
        if b.pose != "standing":
            name = "sit_down" if b.pose == "sitting" else "lie_down"
            via = seat_via(b, goal) if b.pose == "sitting" else bed_via(b, goal)
            out.append(Move(name, t.sit_down if b.pose == "sitting" else t.lie_down, goal_pose, pb,
                            endpoint("standing", goal_pose.anchor, goal_pose.yaw),
                            endpoint(b.pose, b.position, b.body_yaw), via=via[::-1],
                            via_at=(0.4,) if b.pose == "sitting" else (0.3,)))
        return out


def build(characters: list[tuple[str, str]], keys: dict[str, list[KeyState]], planner: Planner,
          progress=None) -> tuple[list[Timeline], list[dict], int]:
    """Timelines for every character, the keyframes' times, and the total duration (ms).

    ``keys[character]`` lists that character's states in keyframe order (every keyframe).
    """
    t = planner.timing
    ids = [c for c, _ in characters]
    n_key = len(keys[ids[0]])
    plans: dict[str, list[list[Move]]] = {c: [] for c in ids}
    crowd = Scheduler(t.separation, Move, planner.walk_time)
    for k in range(n_key - 1):
        step = {}
        for c in ids:
            step[c] = planner.moves(c, keys[c][k], keys[c][k + 1])
            if progress:
                progress()
        step = crowd.schedule(step) if t.separation > 0 else step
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
            for m, d in zip(moves, durs):
                nxt = keys[c][k + 1].keyframe
                seg = Segment(planner.table.move(m.move), "move", nxt, clock / 1000, (clock + d) / 1000,
                              m.begin, m.finish, move=m.move, extra={"from": m.src, "to": m.dst, "via": m.via,
                                                                        "via_at": m.via_at})
                if m.route is not None:
                    seg.waypoints = np.round(m.route.waypoints, 4)
                    seg.length = float(np.linalg.norm(np.diff(seg.waypoints, axis=0), axis=1).sum())
                    seg.extra["clearance"] = m.route.clearance
                segs.append(seg)
                clock += d
        timelines.append(Timeline(c, role, i, segs))
    keyframes = [{"index": keys[ids[0]][k].keyframe, "time": times[k] / 1000, "hold_end": (times[k] + hold) / 1000}
                 for k in range(n_key)]
    return timelines, keyframes, total
