"""Walks planned together: prioritised space-time scheduling within one keyframe transition.

Each character's moves towards keyframe k+1 end when that keyframe begins, so within a
transition a character's whereabouts are a function of the time left before the keyframe.
Walkers are planned one after another (the one with most to do first, then by character
order); each later walker's paths stay as the walk grid found them, and its timing is chosen
against the walks already reserved, so that two characters that walk at the same instant are
never closer than ``separation``:

* **yield** — stop short of the first conflict (``separation`` + 0.3 m before it, at a doorway
  or a corner where the other walker passes) and wait there;
* **go first** — set off earlier and wait, arrived (seated when the move ends on a seat), at
  the end;

trying waits of growing length and keeping the one whose conflicts come latest until none is
left. A walker that still meets others after a few rounds goes entirely before every reserved
walk (and waits at its destination), so a schedule always exists. One that no timing keeps
clear of the still bodies it meets (a narrow lane that someone stands in all the while, or comes
to before it passes) is sent round them, by another lane where one is, and timed again
(``reroute``, the planner's). Waits are ``wait`` moves; a
waiting, standing or seated character is no walker (it has stepped aside), but among schedules
the first kept is one where waiting characters are clear of the walkers too.
"""

from __future__ import annotations

import math
import zlib
import numpy as np

from . import mannequin as mq
from .paths import Route, polyline_length
from .timeline import endpoint

DT = 0.05  # seconds between the samples conflicts are looked for at
WAITS = (0.4, 0.8, 1.2, 1.6, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 13.0)
ROUNDS = 6
RETRIES = 2  # times a transition is planned again with the walkers only a loose level kept clear first
SCAN = np.round(np.arange(0.1, 16.0, 0.15), 3)  # seconds gone first tried one by one where the rounds fail
# (strictness, which still bodies beside a walk's ends are let be, metres of reach given up) tried in turn:
# see Scheduler._conflict
LEVELS = ((2, "rests", 0.0), (1, "rests", 0.0), (1, "rests", 0.08), (1, "ends", 0.08), (0, "ends", 0.0))
REROUTES = 3  # times a walker no timing keeps clear is sent round the still bodies it meets (see Scheduler._reroute)


def speed_factor(character: str, spread: float) -> float:
    """A character's walking speed over the configured one: 1 +- ``spread``, fixed by its id."""
    h = zlib.crc32(character.encode("utf-8")) / 0xFFFFFFFF  # deterministic on every CPU
    return round(1.0 + spread * (2.0 * h - 1.0), 3)


def _ms(seconds: float) -> int:
    return max(1, int(round(seconds * 1000)))


LEGS = mq.THIGH  # metres a seated body's thighs reach forward of its anchor


def body_segment(src: dict, dst: dict, begin, finish) -> tuple[np.ndarray, np.ndarray]:
    """The floor a body takes through a move that is no walk, as a segment (xy), as
    ``vgact evaluate`` counts it: from where the move begins to where it ends (a sitter rising
    sweeps from its seat to its exit), and over the thighs of one who waits or settles seated."""
    a = np.asarray(src.get("position", begin.anchor), float)[:2]
    b = np.asarray(dst.get("position", finish.anchor), float)[:2]
    if src.get("pose") == "sitting" and float(np.linalg.norm(b - a)) < 1e-6:
        yaw = float(src.get("body_yaw", begin.yaw))
        b = a + LEGS * np.array([math.cos(yaw), math.sin(yaw)])
    return a, b


def rest_segment(end: dict, pose) -> tuple[np.ndarray, np.ndarray]:
    """The floor a body holding still at ``end`` (a move's endpoint) takes: a point, or the thighs seated."""
    a = np.asarray(end.get("position", pose.anchor), float)[:2]
    if end.get("pose") != "sitting":
        return a, a
    yaw = float(end.get("body_yaw", pose.yaw))
    return a, a + LEGS * np.array([math.cos(yaw), math.sin(yaw)])


def unseen_waits(moves: list, arriving: bool, departing: bool) -> list[bool]:
    """Which of one transition's moves are waits at the entrance out of sight: before the first
    walk of one who comes in (it has not come in yet), after the last walk of one who leaves
    (it has gone). A waiting character there would stand in the doorway of those who follow."""
    walks = [i for i, m in enumerate(moves) if m.move == "walk"]
    if not walks:
        return [False] * len(moves)
    return [
        m.move == "wait" and ((arriving and i < walks[0]) or (departing and i > walks[-1])) for i, m in enumerate(moves)
    ]


class Track:
    """One character's moves in one transition, sampled on a grid of times before its end."""

    def __init__(self, moves: list, arriving: bool = False, departing: bool = False):
        self.moves = moves
        self.ends = (arriving, departing)
        self.unseen = unseen_waits(moves, arriving, departing)
        self.durs = [_ms(m.duration) for m in moves]
        self.total = sum(self.durs) / 1000
        if moves:
            # where the body rests before and after its moves, and the floor from there to where its
            # walking begins (ends): a seat, the step out in front of it
            self.rests = (
                np.array(rest_segment(moves[0].src, moves[0].begin)),
                np.array(rest_segment(moves[-1].dst, moves[-1].finish)),
            )
            walks = [m for m in moves if m.move == "walk"] or moves
            self.zones = (
                (self.rests[0][0], np.asarray(walks[0].begin.anchor[:2], float)),
                (np.asarray(walks[-1].finish.anchor[:2], float), self.rests[1][0]),
            )

    def walks(self) -> bool:
        return any(m.move == "walk" for m in self.moves)

    def sample(self, t: np.ndarray):
        """Positions (T, 2), walking (T,), waiting (T,), metres walked (T,), in the scene (T,) and the
        body's footprint when not walking, as segments a-b ((T, 2) each, see :func:`body_segment`),
        at times ``t`` <= 0 (before its moves a character holds where they begin)."""
        xy = np.zeros((len(t), 2))
        walking = np.zeros(len(t), bool)
        waiting = np.zeros(len(t), bool)
        walked = np.zeros(len(t))
        here = np.ones(len(t), bool)
        if not self.moves:
            return xy, walking, waiting, walked, here, xy, xy.copy()
        first = last = None
        xy[:] = self.moves[0].begin.anchor[:2]
        fa, fb = np.empty((len(t), 2)), np.empty((len(t), 2))
        fa[:], fb[:] = rest_segment(self.moves[0].src, self.moves[0].begin)
        clock, done = -self.total, 0.0
        ordered = bool(np.all(t[1:] >= t[:-1]))  # the scheduler's grid: index ranges instead of masks
        for m, d, unseen in zip(self.moves, self.durs, self.unseen):
            d = d / 1000
            if ordered:
                lo, hi = np.searchsorted(t, clock - 1e-9, "left"), np.searchsorted(t, clock + d + 1e-9, "right")
                sel, later = slice(lo, max(lo, hi)), slice(hi, None)
            else:
                sel, later = (t >= clock - 1e-9) & (t <= clock + d + 1e-9), t > clock + d + 1e-9
            u = np.clip((t[sel] - clock) / max(d, 1e-9), 0.0, 1.0)
            if m.move == "walk":
                pts, cum = _along(m.route)
                s = u * cum[-1]
                xy[sel, 0], xy[sel, 1] = np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])
                fa[sel], fb[sel] = xy[sel], xy[sel]
                walking[sel] = True
                walked[sel] = done + s
                first = clock if first is None else first
                last = clock + d
                done += cum[-1]
            else:
                a, b = np.asarray(m.begin.anchor[:2]), np.asarray(m.finish.anchor[:2])
                xy[sel] = a + (b - a) * u[:, None]
                fa[sel], fb[sel] = body_segment(m.src, m.dst, m.begin, m.finish)
                waiting[sel] = m.move == "wait" and not unseen
                walked[sel] = done
            xy[later] = m.finish.anchor[:2]
            fa[later], fb[later] = rest_segment(m.dst, m.finish)
            walked[later] = done
            clock += d
        if first is not None and self.ends[0]:
            here &= t >= first - 1e-9  # not come in yet
        if last is not None and self.ends[1]:
            here &= t <= last + 1e-9  # gone
        return xy, walking, waiting, walked, here, fa, fb


def _to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row by row, the distance from points p to segments a-b ((N, 2) each)."""
    ab = b - a
    u = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p - a - u[:, None] * ab, axis=1)


def _zone_gap(a: np.ndarray, b: np.ndarray, z0: np.ndarray, z1: np.ndarray) -> np.ndarray:
    """Distances from segments a-b ((N, 2) each) to the one segment z0-z1 (by their ends: exact
    unless they cross)."""
    z0, z1 = np.broadcast_to(z0, a.shape), np.broadcast_to(z1, a.shape)
    return np.minimum.reduce(
        [_to_segment(a, z0, z1), _to_segment(b, z0, z1), _to_segment(z0, a, b), _to_segment(z1, a, b)]
    )


def _same(a: np.ndarray, b: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """Whether the footprints a-b ((N, 2) each) are the rests ((N, 2, 2)): a body that has not moved off it."""
    return (np.abs(a - rest[:, 0]).max(axis=1) < 1e-6) & (np.abs(b - rest[:, 1]).max(axis=1) < 1e-6)


def _along(route: Route) -> tuple[np.ndarray, np.ndarray]:
    """A route's waypoints and the metres along it at each (worked out once per route: the
    scheduler samples the same walks for every wait it tries)."""
    got = route.__dict__.get("_along")
    if got is None:
        pts = np.asarray(route.waypoints, float)
        cum = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
        cum.flags.writeable = False
        got = route.__dict__["_along"] = (pts, cum)
    return got


def _split(route: Route, s: float) -> tuple[Route, Route, np.ndarray, float]:
    """A route cut ``s`` metres along: the two parts, the cut point, the heading there."""
    pts, cum = _along(route)
    i = int(min(max(np.searchsorted(cum, s, side="right") - 1, 0), len(pts) - 2))
    u = (s - cum[i]) / max(cum[i + 1] - cum[i], 1e-12)
    p = np.round(pts[i] + (pts[i + 1] - pts[i]) * u, 4)
    d = pts[i + 1] - pts[i]
    head = math.atan2(d[1], d[0])
    a = np.vstack([pts[: i + 1], p])
    b = np.vstack([p, pts[i + 1 :]])
    return (Route(a, polyline_length(a), route.clearance), Route(b, polyline_length(b), route.clearance), p, head)


class Scheduler:
    """Prioritised planning of one transition's moves: see the module's docstring."""

    def __init__(self, separation: float, move_class, walk_time, still: float = 0.0, reroute=None):
        self.sep = separation
        self.still = still  # metres a walker keeps from one standing or seated still (0: not kept)
        self.move = move_class  # plan.Move: (move, duration, begin, finish, src, dst, route)
        self.walk_time = walk_time  # (character, length) -> seconds
        # (character, moves, footprints) -> the moves with their walk sent round those still bodies, each way
        # there is (plan.Planner.reroute)
        self.reroute = reroute
        self._loose: set[str] = set()  # walkers kept clear only at a loose level (see _resolve)
        self._order = 0  # how many orders the walkers were planned in (the cached stacks are the last's)

    def schedule(self, plans: dict[str, list], ends: dict[str, tuple[bool, bool]] | None = None) -> dict[str, list]:
        """Each character's moves with the waits that keep walkers apart (same keys as ``plans``);
        ``ends[c]``: whether ``c`` comes in, and whether it leaves, in this transition."""
        ends = ends or {}
        tracks = {c: Track(m, *ends.get(c, (False, False))) for c, m in plans.items()}
        order = sorted(plans, key=lambda c: (-tracks[c].total, list(plans).index(c)))
        walkers = [c for c in order if tracks[c].walks()]
        if len(walkers) < 2:
            return plans
        self._horizon = 0.0
        self._static = [tracks[c] for c in order if not tracks[c].walks()]
        best = None
        for _ in range(RETRIES + 1):
            out, loose = self._plan(plans, tracks, walkers)
            if best is None or len(loose) < len(best[1]):
                best = (out, loose)
            if not loose:
                break
            walkers = [c for c in walkers if c in loose] + [c for c in walkers if c not in loose]
        return best[0]

    def _plan(self, plans: dict[str, list], tracks: dict[str, Track], walkers: list[str]) -> tuple[dict, set]:
        """The walkers timed in the order given, and those of them only a loose level (still bodies
        beside a walk's ends let be, or not looked at) kept clear: planned first on a retry, the
        others are timed round them (one comes to a spot another leaves: the leaver goes first)."""
        self._reserved: list[tuple[str, Track]] = []
        self._loose: set[str] = set()
        self._order += 1  # the stacks of reserved walks are this order's
        out = dict(plans)
        for c in walkers:
            best = self._resolve(c, tracks[c])
            if c in self._loose and self.reroute is not None and self.still > 0:
                best = self._reroute(c, tracks, best)
            out[c] = best.moves
            self._reserved.append((c, best))
        return out, self._loose

    # --- sampling -----------------------------------------------------------------------------
    def _grid(self, need: float) -> np.ndarray:
        if need > self._horizon:
            self._horizon = max(need, 2 * self._horizon, 10.0)
            n = int(math.ceil(self._horizon / DT))
            self._t = -np.arange(n, -1, -1) * DT
            self._cache = {}
        return self._t

    def _samples(self, track: Track):
        key = id(track)
        if key not in self._cache:
            self._cache[key] = (track, track.sample(self._t))
        return self._cache[key][1]

    def _stack(self):
        """The reserved walkers' samples stacked (positions, walking, waiting, here, footprints) and
        each one's resting footprints before and after its moves, kept while the grid stays."""
        key = ("stack", self._order, len(self._reserved))
        if key not in self._cache:
            got = [self._samples(o) for _, o in self._reserved]
            self._cache[key] = tuple(np.stack([g[i] for g in got]) for i in (0, 1, 2, 4, 5, 6)) + (
                np.stack([o.rests[0] for _, o in self._reserved]),
                np.stack([o.rests[1] for _, o in self._reserved]),
                np.stack([np.array(o.zones, float) for _, o in self._reserved]),  # (R, 2, 2, 2)
            )
        return self._cache[key]

    def _conflict(self, track: Track, strict: int, beside: str = "rests", give: float = 0.0, count: bool = False):
        """The first sample where ``track`` walks closer than the separation to a reserved walker
        (``strict`` 2: or to a waiting one) or (``strict`` >= 1) passes within ``still`` of the body
        of one not walking (standing, seated with its thighs, rising, waiting), or stands so in a
        reserved walker's way, as (index, metres walked), or None.

        Some still bodies no timing keeps clear of, and they do not count: with ``beside`` "rests",
        one resting where it begins (ends) the transition that near this walk's own start (goal),
        and this one resting so near a reserved walk's start (goal): two placed side by side; one
        leaving the spot this walk goes to is waited for, one coming to the spot it leaves is left
        before. With ``beside`` "ends" (the fallback), any body within twice ``still`` of either
        end of the walk. ``give``: metres the still bodies' reach is let shrink by (a fallback that
        still keeps off them by more than evaluate's ``still_close``). ``count``: how many samples
        conflict instead."""
        self._grid(track.total + 1.0)
        xy, walking, waiting, walked, here, fa, fb = track.sample(self._t)
        if not self._reserved or not walking.any():
            return 0 if count else None
        oxy, ow, owait, ohere, ofa, ofb, ostart, oend, ozones = self._stack()  # (R, T, 2), (R, T), ...
        wait2 = strict >= 2
        both = (walking & (ow | (owait if wait2 else False))) | (wait2 & waiting & ow)
        r, k = np.nonzero(both)
        near = np.linalg.norm(xy[k] - oxy[r, k], axis=1) < self.sep  # only where both move: the same distances
        bad = np.zeros(len(self._t), bool)
        bad[k[near]] = True
        if strict >= 1 and self.still > 0:
            # this walker past a reserved one's still body, and a reserved walker past this one's
            r, k = self._past_still(track, xy, walking, beside, give)
            bad[k] = True
            r, k = np.nonzero(here & ~walking & ow)
            close = _to_segment(oxy[r, k], fa[k], fb[k]) < self.still - give
            r, k = r[close], k[close]
            if len(k):
                ok = self._unavoidable(track, fa[k], fb[k], None, None, ozones[r], beside, oxy[r, k])
                bad[k[~ok]] = True
        if count:
            return int(bad.sum())
        if not bad.any():
            return None
        i = int(np.argmax(bad))
        return i, float(walked[i])

    def _past_still(self, track: Track, xy, walking, beside: str, give: float) -> tuple[np.ndarray, np.ndarray]:
        """(reserved walker, sample) where ``track`` walks within ``still`` less ``give`` of that one's
        still body, those ``beside`` lets be left out (see :meth:`_conflict`)."""
        _, ow, _, ohere, ofa, ofb, ostart, oend, _ = self._stack()
        r, k = np.nonzero(walking & ohere & ~ow)
        close = _to_segment(xy[k], ofa[r, k], ofb[r, k]) < self.still - give
        r, k = r[close], k[close]
        ok = self._unavoidable(track, ofa[r, k], ofb[r, k], ostart[r], oend[r], None, beside)
        return r[~ok], k[~ok]

    def _blockers(self, track: Track) -> list[tuple[np.ndarray, np.ndarray]]:
        """The still bodies (footprints a-b, each once) that ``track``'s walks pass within ``still`` of."""
        if not self._reserved:
            return []
        self._grid(track.total + 1.0)
        xy, walking = track.sample(self._t)[:2]
        r, k = self._past_still(track, xy, walking, "rests", 0.0)
        ofa, ofb = self._stack()[4:6]
        seen = np.unique(np.round(np.c_[ofa[r, k], ofb[r, k]], 4), axis=0)
        return [(f[:2], f[2:]) for f in seen]

    def _in_way(self, track: Track) -> list[tuple[np.ndarray, np.ndarray]]:
        """Where the reserved walkers rest before and after their moves (footprints a-b), those that
        ``track``'s walks pass within ``still`` of at any time: bodies a lane may hold when it passes."""
        if not self._reserved or not track.walks():
            return []
        self._grid(track.total + 1.0)
        xy, walking = track.sample(self._t)[:2]
        p = xy[walking][:: max(1, int(0.1 / DT))]
        out = []
        for _, o in self._reserved:
            for a, b in o.rests if o.walks() else ():
                if float(_to_segment(p, np.broadcast_to(a, p.shape), np.broadcast_to(b, p.shape)).min()) < self.still:
                    out.append((np.round(a, 4), np.round(b, 4)))
        return out

    def _reroute(self, c: str, tracks: dict[str, Track], best: Track) -> Track:
        """For a walker no timing keeps clear (``_loose``), its walk sent round the still bodies it
        passes too near, then round those too whose rests lie in its way (by another lane, or further
        off beside them: ``reroute``'s ways), the first way that timing keeps clear at a strict level
        (see :meth:`_clear`), up to REROUTES times more adding the bodies the last way tried meets; its
        moves replace the walker's in ``tracks``. ``best`` (and the walker loose) where none does.
        The bodies met come first alone: a rest in its way is often one a walker comes to or leaves
        at another time (two cooks swapping stoves in a galley pass either side of the one still
        there; with a third's spot at the counter opposite avoided too, no way is left)."""
        avoid: list = []
        base, last = tracks[c], best
        for n in range(REROUTES + 1):
            known = {np.r_[a, b].tobytes() for a, b in avoid}
            met = {np.r_[a, b].tobytes(): (a, b) for a, b in self._blockers(last) + (self._in_way(last) if n else [])}
            new = [f for k, f in met.items() if k not in known]
            if not new:
                if n:
                    break
                continue
            avoid += new
            for moves in self.reroute(c, base.moves, avoid):
                track = Track(moves, *base.ends)
                got = self._clear(c, track)
                if got is not None:
                    tracks[c] = track
                    self._loose.discard(c)
                    return got
                last = track
        return best

    def _clear(self, c: str, track: Track) -> Track | None:
        """``track`` with the waits of the first strict level of LEVELS (still bodies looked at, none
        let be but those resting beside its ends) that keeps it clear, or None."""
        for strict, beside, give in LEVELS:
            if strict >= 1 and beside == "rests":
                got = self._search(c, track, strict, beside, give)
                if got is not None:
                    return got
        return None

    def _unavoidable(self, track, a, b, start, end, zones, beside: str, walker=None) -> np.ndarray:
        """Which still bodies (segments a-b, (N, 2) each) near a walk no timing keeps clear of (see
        :meth:`_conflict`): ``start``/``end`` ((N, 2, 2)): the still one's rests, when this track
        walks; ``zones``: the walking one's (its start and goal), when this track stands still."""
        if not len(a):
            return np.zeros(0, bool)
        if beside == "ends":
            ends = np.array([track.moves[0].begin.anchor[:2], track.moves[-1].finish.anchor[:2]], float)
            at = a if walker is None else walker
            return np.linalg.norm(at[:, None, :] - ends[None], axis=2).min(axis=1) < 2 * self.still
        if zones is None:  # the still one rests at its start (end) beside this walk's start (goal)
            (s0, s1), (e0, e1) = track.zones
            at_start = _same(a, b, start) & (_zone_gap(a, b, s0, s1) < self.still)
            at_end = _same(a, b, end) & (_zone_gap(a, b, e0, e1) < self.still)
            return at_start | at_end
        r0, r1 = track.rests
        n = len(a)
        at_start = _same(a, b, np.broadcast_to(r0, (n, 2, 2))) & (
            _zone_gap(a, b, zones[:, 0, 0], zones[:, 0, 1]) < self.still
        )
        at_end = _same(a, b, np.broadcast_to(r1, (n, 2, 2))) & (
            _zone_gap(a, b, zones[:, 1, 0], zones[:, 1, 1]) < self.still
        )
        return at_start | at_end

    # --- candidates ---------------------------------------------------------------------------
    def _wait(self, pose: mq.Pose, seconds: float, at: dict | None = None):
        at = at or endpoint("standing", pose.anchor, pose.yaw)
        return self.move("wait", seconds, pose, pose, at, at)

    def _go_first(self, track: Track, w: float) -> Track:
        last = track.moves[-1]
        return Track(track.moves + [self._wait(last.finish, w, last.dst)], *track.ends)

    def _hold_back(self, c: str, track: Track, walked: float, w: float) -> Track | None:
        """Of the waits at the end (gone first), ``w`` seconds spent instead stopped short of the
        conflict ``walked`` metres along: what follows the stop comes ``w`` later (a walk ends at its
        keyframe, so this is the one way to pass a spot later: one still there has left by then)."""
        n = len(track.moves)
        while n and track.moves[n - 1].move == "wait":
            n -= 1
        spare = sum(track.durs[n:]) / 1000
        if spare < w - 1e-9 or n == len(track.moves):
            return None
        head = Track(track.moves[:n], *track.ends)
        if spare - w > 1e-3:
            head = self._go_first(head, round(spare - w, 3))
        return self._yield(c, head, walked, w)

    def _yield(self, c: str, track: Track, walked: float, w: float) -> Track | None:
        s_stop = walked - (self.sep + 0.3)
        done, out = 0.0, []
        for i, m in enumerate(track.moves):
            if m.move != "walk" or done + m.route.length < s_stop - 1e-6:
                if m.move == "walk":
                    done += m.route.length
                out.append(m)
                continue
            local = s_stop - done
            if local <= 0.05:  # stop where this walk begins
                out += [self._wait(m.begin, w), m] + track.moves[i + 1 :]
                return Track(out, *track.ends)
            if local >= m.route.length - 0.05:
                return None
            a, b, p, head = _split(m.route, local)
            mid = mq.standing((float(p[0]), float(p[1]), 0.0), head)
            here = endpoint("standing", mid.anchor, head)
            first = self.move("walk", self.walk_time(c, a.length), m.begin, mid, m.src, here, a)
            second = self.move("walk", self.walk_time(c, b.length), mid, m.finish, here, m.dst, b)
            return Track(out + [first, self._wait(mid, w), second] + track.moves[i + 1 :], *track.ends)
        return None

    def _resolve(self, c: str, track: Track) -> Track:
        """``track`` with the waits of the first level of LEVELS that keeps it clear; where only the
        last (still bodies not looked at) does, that or going before every reserved walk, whichever
        comes near fewer still bodies. One kept clear only at a loose level is noted (``_loose``)."""
        levels = LEVELS if self.still > 0 else ((2, "rests", 0.0), (0, "rests", 0.0))
        for strict, beside, give in levels:
            got = self._search(c, track, strict, beside, give)
            if got is None:
                continue
            if self.still > 0 and (beside != "rests" or strict < 1):
                self._loose.add(c)
            if strict >= 1 or self.still <= 0:
                return got
            return min((got, self._before_all(track)), key=self._near_still)  # ties: the search's
        self._loose.add(c)
        return self._before_all(track)

    def _near_still(self, track: Track) -> int:
        """How many samples of ``track`` come too near a walker or a still body (the loosest still level)."""
        return self._conflict(track, 1, "ends", LEVELS[-2][2], count=True)

    def _search(self, c: str, track: Track, strict: int, beside: str, give: float) -> Track | None:
        """Waits that keep ``track`` clear at one level: rounds of candidates (yield, go first, hold
        back, for each wait of WAITS), each round going on from the one whose next conflict comes
        latest; None when a round gets no further."""
        cand = track
        for _ in range(ROUNDS):
            hit = self._conflict(cand, strict, beside, give)
            if hit is None:
                return cand
            best = None
            for w in WAITS:
                for opt in (
                    self._yield(c, cand, hit[1], w),
                    self._go_first(cand, w),
                    self._hold_back(c, cand, hit[1], w),
                ):
                    if opt is None:
                        continue
                    h = self._conflict(opt, strict, beside, give)
                    if h is None:
                        return opt
                    score = (h[1], -w)  # how far it walks before the next conflict, then the shorter wait
                    if best is None or score > best[0]:
                        best = (score, opt)
            if best is None or best[0][0] <= hit[1] + 1e-6:
                break
            cand = best[1]
        return self._scan(track, strict, beside, give)

    def _scan(self, track: Track, strict: int, beside: str, give: float) -> Track | None:
        """The shortest wait of a fine scan (SCAN) spent at the end (gone first) that keeps ``track``
        clear at one level: the rounds follow the conflict that comes latest, and a walk slipped in
        a little earlier between two others (arriving before its keyframe, not long before) is
        one they step over."""
        for w in SCAN:
            opt = self._go_first(track, float(w))
            if self._conflict(opt, strict, beside, give) is None:
                return opt
        return None

    def _before_all(self, track: Track) -> Track:
        """Walk before every reserved walk starts, then wait at the destination."""
        self._grid(track.total + 1.0)
        walking = track.sample(self._t)[1]
        starts = [self._t[np.argmax(self._samples(o)[1])] for _, o in self._reserved if self._samples(o)[1].any()]
        if not walking.any() or not starts:
            return track
        last = self._t[len(walking) - 1 - int(np.argmax(walking[::-1]))]
        w = max(0.0, float(last - min(starts))) + 0.5
        return self._go_first(track, round(w, 3))
