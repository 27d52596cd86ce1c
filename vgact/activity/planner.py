"""The built-in reasoner's planner: what it plans from (the world, the knowledge base, the cast,
the scene type, the brief's wishes), its planning state (:class:`~vgact.activity.state.PlanState`,
``self.s``) and the questions its behaviours, visits and keyframe steps ask of both: which
activities a character may do now, where, with whom, at what walking cost, in which words.

It imports none of its users (the reasoner, behaviours.py, visits.py take a planner), so the
behaviours depend on the planner and its state, not on the reasoner that drives them.
"""

from __future__ import annotations

import math
from typing import Iterable

from .cast import Cast, Member, TypeGuess
from .check import CHAR_RE
from .knowledge import Activity, Knowledge, SceneType
from .kbtypes import SERVE, TALK
from .seats import Seats
from . import clock as clockmod
from . import coverage, story
from .state import PlanState, St, third
from .world import World

SERVE_APART = 1.5  # metres between two clients' seats at one object that two staff may serve at once
"""Where nobody comes over to talk, help or bring something, and nothing else is done there."""
ABSENT, AWAY, LEAVE = "absent", "away", "leave"
PACE = 6.0  # weight factor of a visitor's script's next step


def _apart(a, b) -> float:
    return float(math.dist(a.center[:2], b.center[:2]))


class Planner:
    """What the built-in reasoner plans from, its planning state ``s`` and the questions asked of
    them (see the module docstring)."""

    def __init__(
        self,
        world: World,
        kb: Knowledge,
        cast: Cast,
        stype: SceneType,
        seed: int = 0,
        boosted: Iterable[str] = (),
        max_change_share: float = 0.5,
        user_states: dict[int, dict] | None = None,
        guess: TypeGuess | None = None,
        avoided: Iterable[str] = (),
    ):
        self.world = world
        self.kb = kb
        self.cast = cast
        self.stype = stype
        self.seed = seed
        self.boosted = frozenset(boosted)
        self.avoided = frozenset(avoided)  # (a scenario's: nobody goes to bed during the party)
        self.favour = tuple(
            a for a in self.boosted if kb.activities.get(a) is not None and kb.activities[a].with_ == "celebrant"
        )
        self.favour_all = tuple(sorted(a for a in self.boosted if kb.activities.get(a) is not None))
        self.share = max_change_share
        self.user_states = user_states or {}
        self.guess = guess
        self.members = cast.by_id
        self.answers = kb.answer_verbs
        self.then_targets = {a.then for a in kb.activities.values() if a.then} | {
            a.client_then for a in kb.activities.values() if a.client_then
        }
        self.fetched_for = {a.fetch: a.name for a in kb.activities.values() if a.fetch}
        """A fetching trip -> the activity one does coming back from it (activities.toml ``fetch``)."""
        self.done_verbs = frozenset(a.verb for a in kb.activities.values() if a.done)
        self._reach: dict[tuple, list[str]] = {}
        """(scene type, role, auto) -> the activities its characters can be in (reachable)."""
        self._auto = self._auto_activities()
        self.clock: clockmod.Clock | None = None
        """The activity's time of day (activity/clock.py), set by the stage; None: no clock."""
        self.s = PlanState(ids=[m.id for m in cast.members])
        """The planning state (rebuilt by the reasoner before each keyframe)."""

    def _auto_activities(self) -> dict[str, Activity]:
        """One activity per use of each category in the scene (for roles with ``auto``)."""
        out = {}
        present = sorted({o.kind for o in self.world.objects.values() if o.entry is not None and o.entry.uses})
        for k in present:
            for u in self.kb.categories[k].uses:
                if u.verb in self.kb.verbs_with("auto") or u.verb in self.answers:
                    continue
                name = f"auto:{k}:{u.verb}"
                out[name] = Activity(
                    name,
                    u.verb,
                    "use",
                    (k,),
                    u.pose,
                    u.target,
                    duration=(1, 2),
                    thought=f"goes to {u.verb} at {{object}}",
                )
        return out

    def activity(self, name: str | None) -> Activity | None:
        """The activity named ``name``: the knowledge base's, or one of the scene's auto uses (None for None)."""
        if name is None:
            return None
        return self.kb.activities.get(name) or self._auto.get(name)

    def repertoire(self, m: Member, start: bool = False, timed: bool = True) -> dict[str, float]:
        """Activity -> weight for ``m`` (its role's, the scene's auto uses, the brief's favourites;
        ``timed``: as the clock makes them now)."""
        role = m.role
        base = dict(role.start if start and role.start else role.activities)
        if role.after and m.id in self.s.had_service:
            base = dict(role.after)
        if role.auto:
            for name in self._auto:
                base.setdefault(name, coverage.weight(self, name, m))  # (unused objects first: coverage.py)
        if not start and (role.party == "all" or role.client):  # a scenario's own acts: the cake, the song
            for name in self.favour:
                host_only = self.kb.activities[name].kind == SERVE  # the hosts bring the cake, once
                if host_only and (role.key == "guest" or role.client or name in self.s.done_once):
                    continue
                base.setdefault(name, 3.0)
        only = role.only
        if timed:  # (sleep at night, meals at meal times: activity/clock.py)
            base = clockmod.shape(self.clock, base, self.s.index, lambda: self.meals_of(m.id))
        return pace(
            self,
            m,
            {
                a: w * (4.0 if a in self.boosted else 1.0)
                for a, w in base.items()
                if w > 0 and a not in self.avoided and (a not in only or m.role_name in only[a])
            },
        )

    def meals_of(self, c: str) -> tuple[bool, bool]:
        """(whether ``c`` has had a meal so far, whether anyone has): the clock's (activity/clock.py)."""
        verbs = {self.kb.activities[a].verb for a in clockmod.meal_activities() if a in self.kb.activities}
        return clockmod.meals(self.s.history, verbs, c, {n: a.verb for n, a in self.kb.activities.items()})

    def reachable(self, m: Member) -> list[str]:
        """The activities ``m`` can be in: its repertoire and what follows from it (``then``,
        ``client_then``, the answers to the user)."""
        key = (m.role.scene_type, m.role.key, m.role.auto)
        cache = self._reach
        if key not in cache:
            out = list(self.repertoire(m, timed=False)) + list(m.role.after)
            out += [r.activity for r in self.stype.responses if r.role == m.role.key]
            out += [
                a.client_then for a in self.kb.activities.values() if a.client_then and m.role.key in a.partner_roles()
            ]
            i = 0
            while i < len(out):
                a = self.activity(out[i])
                for nxt in (a.then, a.client_then, a.fetch) if a else ():
                    if nxt and nxt not in out:
                        out.append(nxt)
                i += 1
            cache[key] = out
        return cache[key]

    def match(self, m: Member, st: St) -> str | None:
        """The activity ``st`` belongs to: one ``m`` can be in, else any with its verb and place."""
        if st.act:
            return st.act
        o = self.world.objects.get(st.ref)
        kinds = set()
        if o is not None:
            kinds = {o.kind} | {self.world.objects[x].kind for x in self.world.served_by(o.name)}
            tgt = self.world.objects.get(st.target) if st.target else None
            if tgt is not None:
                kinds.add(tgt.kind)
        for names in (self.reachable(m), list(self.kb.activities)):
            for name in names:
                a = self.activity(name)
                if a is None or (a.verb != st.verb and a.lead_verb != st.verb):
                    continue
                if a.kind in ("stay", TALK, SERVE) or set(a.at) & kinds or set(a.lead_at) & kinds:
                    return name
        return None

    def allowed(self, c: str, verb: str) -> bool:
        """Whether ``c`` may begin a state with ``verb`` now (its script, scripts.toml)."""
        p = self.s.progress.get(c)
        return p is None or (p.allows(verb) and party_allows(self, c, verb))

    def answer_allowed(self, c: str, verb: str) -> bool:
        """Whether ``c`` may answer ``verb`` (a guest orders only once, after reading the menu)."""
        soc = self.kb.answer_of(verb)
        return soc is None or not soc.answer or self.allowed(c, soc.answer)

    def user_answer_allowed(self, c: str, st: St, verb: str) -> bool:
        """Whether the user ``c``, held in ``st``, may be answered with ``verb``: the answer is the
        step the user is at, or one its script allows from there (a user reading the menu is asked
        for its order, not brought its dishes)."""
        soc = self.kb.answer_of(verb)
        if soc is None or not soc.answer:
            return True
        m = self.members[c]
        script = self.kb.script_for(m.role.scene_type, m.role.key)
        if script is None or script.step_of(soc.answer) is None or script.step_of(st.verb) is None:
            return True  # (a user off its script, waiting at the bar, may be served what it asks)
        if script.step_of(soc.answer) == script.step_of(st.verb):
            return True
        return story.progress(script, [(0, st.verb)], None, c).allows(soc.answer)

    def _chatting(self, st: St) -> bool:
        """A conversation (talk, greet) with someone: when it ends, one goes back to what one was doing."""
        soc = self.kb.answer_of(st.verb)
        return bool(st.target and CHAR_RE.match(st.target) and soc is not None and soc.answer == soc.verb)

    def _temporary(self, m: Member, st: St) -> bool:
        a = self.activity(st.act)
        if st.verb in self.answers and st.target and CHAR_RE.match(st.target):
            return True
        return a is not None and (a.away or bool(a.then) or a.name in self.then_targets)

    def user_state(self, c: str, t: int) -> St | None:
        """The user's avatar ``c``'s fixed state at keyframe ``t`` (``--user``), or None."""
        s = self.user_states.get(t)
        if s is None:
            return None
        return St.from_json({**s, "character": c})

    def draw(self, weights: dict[str, float], exclude: set[str] = frozenset()) -> list[str]:
        """Activity names in a weighted random order without repetition."""
        items = [(a, w) for a, w in sorted(weights.items()) if a not in exclude and w > 0]
        out = []
        while items:
            total = sum(w for _, w in items)
            x = self.s.rng.random() * total
            for i, (a, w) in enumerate(items):
                x -= w
                if x <= 0 or i == len(items) - 1:
                    out.append(a)
                    items.pop(i)
                    break
        return out

    def hazard(self, c: str) -> float:
        """The chance that ``c`` ends its current activity now: 0 before its shortest duration, 1 from its longest."""
        a = self.activity(self.s.cur[c].act)
        lo, hi = a.duration if a else (1, 3)
        d = self.s.dwell.get(c, 1)
        if d < lo:
            return 0.0
        if d >= hi:
            return 1.0
        return 1.0 / (hi - d + 1)

    def script_next(self, m: Member) -> list[str]:
        """Activities of ``m``'s repertoire that do a step of its script which it may begin now and
        has not done (after being served: eating), in the script's order."""
        p = self.s.progress.get(m.id)
        if p is None or p.script is None:
            return []
        order = {stp.name: i for i, stp in enumerate(p.script.steps)}
        out = []
        for name in sorted(self.repertoire(m)):
            act = self.activity(name)
            stp = p.script.step_of(act.verb) if act is not None else None
            if stp is not None and stp.name not in p.done and self.allowed(m.id, act.verb):
                out.append((order[stp.name], name))
        return [name for _, name in sorted(out)]

    def fallback(self, m: Member, led: Seats, new: dict[str, St]) -> St:
        """Nothing else fits: stay put and wait (still a state change)."""
        st = self.s.cur[m.id]
        e = self.kb.engine
        verb = e.wait if st.verb != e.wait else (e.phone if st.pose != "lying" else e.rest)
        led.put(st.ref, st.pose, m.id)
        return St(
            st.pose, st.ref, verb, None, f"{third(verb)} {'at' if st.pose == 'standing' else 'on'} {st.ref}", None
        )

    def idle(self, m: Member, origin: str, led: Seats, new: dict[str, St], start: bool = False) -> dict[str, St]:
        """A plain state at ``origin`` or nearby (for the first keyframe when nothing else fits)."""
        o = self.world.objects[origin]
        pose = m.role.home_pose if origin == m.home else "standing"
        if not led.free(origin, pose, m.id, soft=True):
            pose = "standing"
        if pose == "sitting" and o.sit == 0 or pose == "lying" and o.lie == 0:
            pose = "standing"
        led.put(origin, pose, m.id)
        e = self.kb.engine
        verb = {"sitting": e.sit, "lying": e.rest, "standing": e.stand}[pose]
        return {
            m.id: St(
                pose,
                origin,
                verb,
                None,
                f"{third(verb.split()[0])}{' by' if verb == e.stand else ''} "
                f"{'at' if pose == 'standing' else 'on'} {origin}",
            )
        }

    def path(self, a: str | None, b: str) -> str:
        """``"; "`` and the walk from ``a`` to ``b`` for a thought (nothing at the start or staying in place)."""
        if self.s.starting or not a or a == b or a not in self.world.objects:
            return ""
        return "; " + self.world.path_text(a, b)

    def pose_of(self, a: Activity, kind: str | None) -> tuple[str, bool, str]:
        """(pose, from a seat, target kind) of ``a`` at a category."""
        e = self.kb.categories.get(kind) if kind else None
        u = e.use(a.verb) if e else None
        if u is None and e is not None and a.pose:
            u = e.use(a.verb, a.pose)
        pose = a.pose or (u.pose if u else "standing")
        from_seat = bool(u and u.from_seat) or (
            pose == "sitting" and e is not None and e.sit == 0 and bool(e.reach or e.watch)
        )
        target = a.target or (u.target if u else "object")
        return pose, from_seat, target

    def candidates(self, m: Member, a: Activity) -> list:
        """Objects of ``a.at`` that fit its rooms and zone, in preference order."""
        objs = self.world.of_kind(*a.at)
        if m.zone:
            objs = [o for o in objs if self.world.zone_of(o.name) in m.zone]
        if a.rooms and self.world.room_types:
            inside = [o for o in objs if o.room_type in a.rooms]
            if inside:
                objs = inside
            elif any(r in self.world.room_types for r in a.rooms):
                return []
        if a.where == "zone" and m.role.zone == "home_room" and m.home:
            objs = [o for o in objs if self.world.same_zone(m.home, o.name)]
        return objs

    def party_near(self, m: Member, place: str, new: dict[str, St]) -> bool:
        """Whether someone of ``m``'s party is at ``place`` or at the object it belongs to (a party keeps together)."""
        if not m.party:
            return False
        anchor = self.world.anchor(place)
        for other in self.cast.members:
            if other.id == m.id or other.party != m.party:
                continue
            st = new.get(other.id) or self.s.cur.get(other.id)
            if st is not None and (st.ref == place or self.world.anchor(st.ref) == anchor):
                return True
        return False

    def in_use(self, name: str, new: dict[str, St]) -> bool:
        """Whether someone sits at, stands at or uses ``name`` (a table with guests)."""
        places = {name, *self.world.seats_of(name)}
        for c in self.s.ids:
            st = new.get(c) or self.s.cur.get(c)
            if st is not None and (st.ref in places or st.target == name):
                return True
        return False

    def used_with(self, name: str, verb: str, new: dict[str, St], but: str) -> bool:
        """Whether someone other than ``but`` does ``verb`` with ``name`` (a computer in use)."""
        for c in self.s.ids:
            st = new.get(c) or self.s.cur.get(c)
            if c != but and st is not None and st.verb == verb and name in (st.target, st.ref):
                return True
        return False

    def cost(self, origin: str | None, place: str) -> float:
        """The walking distance from ``origin`` to ``place`` (from nowhere: a random cost, so any place may
        be first)."""
        if origin is None or origin not in self.world.objects:
            return self.s.rng.random() * 10
        return self.world.walk(origin, place)

    def say(self, a: Activity, obj: str | None, partner: str | None = None) -> str:
        """The thought of doing ``a`` at ``obj`` (with ``partner``): the activity's own words, else its verb."""
        text = a.thought or f"{third(a.verb)}"
        try:
            return text.format(object=obj or "", partner=partner or "")
        except (KeyError, IndexError, ValueError):
            return text

    def answer(self, who: str, to: str, verb: str, new: dict[str, St], led: Seats, start: bool = False) -> None:
        """``who`` turns to ``to`` and answers ``verb`` (unless it is the user's avatar)."""
        if self.members[who].user:
            return
        soc = self.kb.answer_of(verb)
        if soc is None or not soc.answer:
            return
        st = new.get(who) if (start and who in new) else self.s.cur.get(who)
        if st is None:
            return
        if who in new and not start:
            return  # already changed this keyframe
        says = soc.says.format(partner=to) if soc.says else f"{third(soc.answer)} {to}"
        new[who] = St(st.pose, st.ref, soc.answer, to, says, None)
        led.put(st.ref, st.pose, who)

    def partners(self, m: Member, a: Activity, origin: str | None, new: dict[str, St], start: bool) -> list[str]:
        """Who ``m`` may do ``a`` with, nearest first."""
        out = []
        roles = a.partner_roles()
        for o in self.cast.members:
            if o.id == m.id or o.user:
                continue
            if a.with_ == "celebrant" and o.id != self.cast.celebrant:
                continue
            if a.with_ == "party" and not (m.party and o.party == m.party):
                continue
            if a.with_ == "colleague" and (o.role.client or m.role.client or o.role.scene_type != m.role.scene_type):
                continue
            if not self.answer_allowed(o.id, a.verb) or (a.lead_verb and not self.allowed(o.id, a.verb)):
                continue
            if roles and o.role.key not in roles:
                continue
            if o.id in self.s.lead or o.id in self.s.lead.values():
                continue  # busy answering someone, or someone answers them
            if not start and o.id in new:
                continue
            if start and o.id in new and new[o.id].target and CHAR_RE.match(new[o.id].target or ""):
                continue
            st = new.get(o.id) if start else self.s.cur.get(o.id)
            if st is None or st.absent or (a.kind == TALK and a.pose and st.pose != a.pose):
                continue  # (a hand is lent to someone standing at a task, not to someone at dinner)
            if self.world.objects[st.ref].kind in self.kb.kinds("private") or (a.kind == TALK and st.pose == "lying"):
                continue  # (nobody talks to someone on the toilet, in the shower, or lying in bed)
            if a.kind == TALK and not start and self.hazard(o.id) <= 0 and self.s.cur[o.id].act is not None:
                continue  # who has just settled into something is not talked out of it at once
            if a.kind == TALK and not start and CHAR_RE.match(self.s.cur[o.id].target or ""):
                continue  # nor pulled out of a conversation
            cost = self.cost(origin, st.ref)
            if math.isfinite(cost):
                out.append((cost, o.id))
        out.sort()
        if a.with_ == "party" and m.arrives:  # a guest who has just come in says hello to the hosts first
            hosts = [x for _, x in out if not self.members[x].arrives]
            return hosts or [x for _, x in out]
        return [x for _, x in out]

    def pick(self, options: list[str], k: int = 3) -> str:
        """One of the first ``k`` options, the nearer ones likelier."""
        head = options[:k]
        return self.s.rng.choices(head, weights=list(range(len(head), 0, -1)))[0]

    def beside(self, c: str, st: St, led: Seats) -> tuple[str, str] | None:
        """Where ``c`` goes to be with someone in state ``st``: a free seat beside them, else
        standing at their table, desk or seat."""
        if st.pose == "sitting":
            anchor = self.world.anchor(st.ref)
            seats = [st.ref] if self.world.objects[st.ref].kind not in self.kb.kinds("solo_seat") else []
            seats += [s for s in self.world.seats_of(anchor) if s != st.ref] if anchor != st.ref else []
            for s in seats:
                if self.world.objects[s].kind in self.kb.kinds("solo_seat"):
                    continue
                if led.free(s, "sitting", c):
                    return s, "sitting"
            if led.free(anchor, "standing", c, soft=True):
                return anchor, "standing"
            return None
        if led.free(st.ref, "standing", c, soft=True) or len(led.holders(st.ref, "standing") - {c}) < 3:
            return st.ref, "standing"  # (a third may join two who stand at a stove, to talk)
        return None

    def served_now(self, anchor: str, me: str, new: dict[str, St], seat: str | None = None) -> bool:
        """Whether someone else is serving at ``anchor`` in this keyframe (one waiter to a table);
        with ``seat`` (the client's), only someone serving a client within SERVE_APART of it (two
        guests far apart at one long bar are served by two)."""
        for c in self.s.ids:
            if c == me:
                continue
            st = new.get(c) or self.s.cur.get(c)
            if st is not None and st.ref == anchor and st.pose == "standing" and st.target and CHAR_RE.match(st.target):
                a = self.activity(st.act)
                if a is None or a.kind != SERVE:
                    continue
                other = (new.get(st.target) or self.s.cur.get(st.target)) if seat is not None else None
                if (
                    other is None
                    or _apart(self.world.objects[seat].box, self.world.objects[other.ref].box) < SERVE_APART
                ):
                    return True
        return False


def visitor(m: Member) -> bool:
    """Whether ``m`` comes and goes (a visitor's role, not the user, not a scenario's guest)."""
    return m.role.visits is not None and not m.user and not m.arrives


def party_allows(r: "Planner", c: str, verb: str) -> bool:
    """Whether a party step (one pays for the table) may begin: all of the party in the scene are ready for it."""
    m = r.members[c]
    script = r.kb.script_for(m.role.scene_type, m.role.key) if visitor(m) and m.party else None
    st = script.step_of(verb) if script is not None else None
    if st is None or not st.party:
        return True
    for o in r.cast.members:
        p = r.s.progress.get(o.id)
        if o.party == m.party and o.id in r.s.cur and not r.s.cur[o.id].absent and p is not None:
            if not all(a in p.done or a in p.shared for a in st.after):
                return False
    return True


def with_party(r: "Planner", m: Member, new: dict[str, St], order: list[str]) -> list[str]:
    """A visitor's first activities with its party's first (a table of guests is at one point of
    its visit: all eating, or all at the menu), where one of them has begun already."""
    if not visitor(m) or not m.party:
        return order
    for o in r.cast.members:
        st = new.get(o.id)
        if o.id != m.id and o.party == m.party and st is not None and st.act in order:
            return [st.act] + [a for a in order if a != st.act]
    return order


def party_free(r: "Planner", m: Member, verb: str, new: dict[str, St]) -> bool:
    """Whether no one of ``m``'s party begins the same party step in this keyframe already (one pays)."""
    script = r.kb.script_for(m.role.scene_type, m.role.key) if visitor(m) and m.party else None
    st = script.step_of(verb) if script is not None else None
    if st is None or not st.party:
        return True
    mates = {o.id for o in r.cast.members if o.party == m.party and o.id != m.id}
    return not any(c in mates and s.verb in st.verbs for c, s in new.items())


def pace(r: "Planner", m: Member, weights: dict[str, float]) -> dict[str, float]:
    """A visitor's weights with the script's next steps favoured (a guest who has eaten goes to pay)."""
    if not visitor(m):
        return weights
    script = r.kb.script_for(m.role.scene_type, m.role.key)
    p = r.s.progress.get(m.id)
    if script is None or p is None:
        return weights
    out = {}
    total = sum(weights.values())
    for name, w in weights.items():
        a = r.activity(name)
        st = script.step_of(a.verb) if a is not None else None
        nxt = st is not None and st.name != LEAVE and st.name not in p.done and p.allows(a.verb)
        out[name] = max(w * PACE, total) if nxt else w  # (as likely as all the rest together)
    return out
