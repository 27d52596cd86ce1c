"""The built-in reasoner of Task II: keyframes planned from the knowledge base, offline and
seeded (same seed, same activity).

It is rule-based and says so. Keyframe by keyframe:

1. Who changes. Each character holds its state for the activity's ``duration`` (keyframes): the
   chance to change rises from 0 at the shortest duration to 1 at the longest. At most
   ``max_change_share`` of the characters change of their own accord in one keyframe (so not
   everyone changes at once), and at least one does (a keyframe is a state change). Someone
   tied to another (a guest ordering from a waiter, a listener in a meeting, a customer in the
   barber chair) changes when the other does.
2. What next. A short trip (``away``: a coffee, the toilet, the printer) is followed by going
   back to what one was doing; an activity with ``then`` is followed by that one (the toilet, then
   washing hands); otherwise the next activity is drawn from the role's weighted repertoire,
   favouring what ``--brief`` names, never the one just finished.
3. Where. The nearest suitable free object by walking along the scene graph (the en-suite
   bathroom from the bedroom, the kitchen sink to wash an apple): free seats only, own places
   (desks, beds, a guest's seat, the place one left for a minute) kept for their owners,
   parties kept together (a family member who sits down to watch tv joins the others there).
4. With whom. A conversation gets an answer (the partner turns to the one who came over), a
   waiter serves a seated guest who has not been served lately, a barber calls the next waiting
   customer to the chair, a meeting gathers colleagues at the meeting-room table facing its
   presenter, a family sits down to dinner together.
5. The thought. Every state says why, and every move writes its walk through the scene graph,
   ``area_1:object_5-bed -> area_2 -> area_0:object_0-sink``.

The reasoner keeps nothing between calls: each chunk is planned from the keyframes before it,
so ``--extend`` continues an activity exactly as a longer run would have.
"""

from __future__ import annotations

import math
import random
from dataclasses import replace
from typing import Iterable

from .cast import Cast, Member, TypeGuess, sharing_rule
from .check import CHAR_RE, state_key
from .knowledge import Activity, Knowledge, SceneType
from .behaviours import KINDS, PRIVATE_KINDS, Step
from .seats import Seats
from . import story, visits
from .state import St, gerund, third
from .world import World

SERVE_APART = 1.5  # metres between two clients' seats at one object that two staff may serve at once


def _apart(a, b) -> float:
    return float(math.dist(a.center[:2], b.center[:2]))


SEAT_KINDS_NOT_FOR_SITTING_AROUND = ("toilet", "bed", "barber_chair")


_STILL = {"phone": "stays on the phone", "use toilet": "is still on the toilet", "take a shower": "is still in the shower",
          "sleep": "sleeps on", "wait": "is still waiting", "stand by": "is still waiting", "rest": "rests a little longer"}


_WITH = {"listen": "to", "present": "to", "cut hair": "of", "take order": "of", "order": "from",
         "get a haircut": "from", "serve food": "to", "serve drinks": "to", "thank": "", "greet": "",
         "examine": "", "check on": "", "help": "", "bring a drink": "to", "help out": "",
         "get examined": "by", "reply": "to", "ask for help": "", "check in": "with", "check in visitor": ""}


class Reasoner:
    """Plans keyframes for a cast in a world (see the module docstring)."""

    def __init__(self, world: World, kb: Knowledge, cast: Cast, stype: SceneType, seed: int = 0,
                 boosted: Iterable[str] = (), max_change_share: float = 0.5,
                 user_states: dict[int, dict] | None = None, guess: TypeGuess | None = None,
                 avoided: Iterable[str] = ()):
        self.world = world
        self.kb = kb
        self.cast = cast
        self.stype = stype
        self.seed = seed
        self.boosted = frozenset(boosted)
        self.avoided = frozenset(avoided)  # (a scenario's: nobody goes to bed during the party)
        self.favour = tuple(a for a in self.boosted if kb.activities.get(a) is not None
                            and kb.activities[a].with_ == "celebrant")
        self.favour_all = tuple(sorted(a for a in self.boosted if kb.activities.get(a) is not None))
        self.share = max_change_share
        self.user_states = user_states or {}
        self.guess = guess
        self.members = cast.by_id
        self.ids = [m.id for m in cast.members]
        self.answers = kb.answer_verbs
        self.then_targets = {a.then for a in kb.activities.values() if a.then} | {
            a.client_then for a in kb.activities.values() if a.client_then}
        self._auto = self._auto_activities()
        self._starting = False
        self.done_verbs = frozenset(a.verb for a in kb.activities.values() if a.done)

    # --- the repertoire ------------------------------------------------------------------------
    def _auto_activities(self) -> dict[str, Activity]:
        """One activity per use of each category in the scene (for roles with ``auto``)."""
        out = {}
        present = sorted({o.kind for o in self.world.objects.values() if o.entry is not None and o.entry.uses})
        for k in present:
            for u in self.kb.categories[k].uses:
                if u.verb in ("sit", "sleep", "cut hair", "get a haircut", "use toilet") or u.verb in self.answers:
                    continue
                name = f"auto:{k}:{u.verb}"
                out[name] = Activity(name, u.verb, "use", (k,), u.pose, u.target, duration=(1, 2),
                                     thought=f"goes to {u.verb} at {{object}}")
        return out

    def activity(self, name: str | None) -> Activity | None:
        if name is None:
            return None
        return self.kb.activities.get(name) or self._auto.get(name)

    def repertoire(self, m: Member, start: bool = False) -> dict[str, float]:
        """Activity -> weight for ``m`` (its role's, the scene's auto uses, the brief's favourites)."""
        role = m.role
        base = dict(role.start if start and role.start else role.activities)
        if role.after and m.id in getattr(self, "had_service", ()):
            base = dict(role.after)
        if role.auto:
            for name in self._auto:
                base.setdefault(name, 1.0)
        if not start and (role.party == "all" or role.client):  # a scenario's own acts: the cake, the song
            for name in self.favour:
                host_only = self.kb.activities[name].kind == "serve"  # the hosts bring the cake, once
                if host_only and (role.key == "guest" or role.client or name in self.done_once):
                    continue
                base.setdefault(name, 3.0)
        only = role.only
        return visits.pace(self, m, {a: w * (4.0 if a in self.boosted else 1.0) for a, w in base.items()
                                     if w > 0 and a not in self.avoided and (a not in only or m.role_name in only[a])})

    def reachable(self, m: Member) -> list[str]:
        """The activities ``m`` can be in: its repertoire and what follows from it (``then``,
        ``client_then``, the answers to the user)."""
        key = (m.role.scene_type, m.role.key, m.role.auto)
        cache = self.__dict__.setdefault("_reach", {})
        if key not in cache:
            out = list(self.repertoire(m)) + list(m.role.after)
            out += [r.activity for r in self.stype.responses if r.role == m.role.key]
            out += [a.client_then for a in self.kb.activities.values()
                    if a.client_then and m.role.key in a.partner_roles()]
            i = 0
            while i < len(out):
                a = self.activity(out[i])
                for nxt in (a.then, a.client_then) if a else ():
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
                if a.kind in ("stay", "talk", "serve") or set(a.at) & kinds or set(a.lead_at) & kinds:
                    return name
        return None

    # --- the planning state, rebuilt from the keyframes so far ---------------------------------
    def _rebuild(self, history: list[dict]) -> None:
        self.history = history
        self.cur: dict[str, St] = {}
        self.dwell: dict[str, int] = {}
        self.resume: dict[str, St | None] = {}
        self.served: dict[str, int] = {}
        self.had_service: set[str] = set()
        runs: dict[str, list[tuple[St, int]]] = {c: [] for c in self.ids}
        for kf in history:
            for s in kf["states"]:
                c = s["character"]
                if c not in runs:
                    continue
                st = St.from_json(s)
                if runs[c] and runs[c][-1][0].key() == st.key():
                    prev, n = runs[c][-1]
                    runs[c][-1] = (prev, n + 1)
                else:
                    runs[c].append((st, 1))
                t = st.target
                if t and CHAR_RE.match(t) and st.verb in {x for x in self.kb.social if x not in ("talk", "greet", "listen")}:
                    self.served[t] = kf["index"]
                if st.verb in self.done_verbs:
                    self.had_service.add(c)
                if st.verb in self.answers and st.verb != "talk" and st.pose == "sitting":
                    o = self.world.objects.get(st.ref)
                    if o is not None and o.kind == "barber_chair":
                        self.had_service.add(c)
        script = {c: self.kb.script_for(self.members[c].role.scene_type, self.members[c].role.key) for c in self.ids}
        party = {c: self.members[c].party for c in self.ids}
        shared = story.party_steps(history, script.get, party.get)
        self.progress = {c: story.progress(script[c], story.runs_of(history, c), shared.get(party[c]), c)
                         for c in self.ids}
        self.done_once = {n for n in self.favour for kf in history for s in kf["states"]
                          if (s.get("interaction") or {}).get("verb") == self.kb.activities[n].verb}
        self.stayed: set[str] = set()
        self.recent: dict[str, set[str]] = {}
        for c in self.ids:
            # what one did lately is not what one does next (no tidying the table every third keyframe)
            # (seeing people again is fine: talks, service and group activities are not counted)
            self.recent[c] = {n for n in (self.match(self.members[c], x) for x, _ in runs[c][-4:-1])
                              if n and self.activity(n).kind in ("use", "stay") and self.activity(n).target != "party"}
            if runs[c]:
                st, n = runs[c][-1]
                st.act = self.match(self.members[c], st)
                self.cur[c] = st
                self.dwell[c] = n
                if len(runs[c]) > 1 and runs[c][-2][0].ref == st.ref:
                    self.stayed.add(c)
                if len(runs[c]) > 2 and runs[c][-3][0].key() == st.key() and runs[c][-2][1] == 1:
                    self.dwell[c] += runs[c][-3][1]  # (back to the meal after a word: it has lasted that long)
        self.lead: dict[str, str] = {}
        for c, st in self.cur.items():
            t = st.target
            if not (t and t in self.cur and CHAR_RE.match(t)):
                continue
            other = self.cur[t]
            soc = self.kb.answer_of(other.verb)
            if other.target == c and soc is not None and soc.answer == st.verb and st.verb != other.verb:
                self.lead[c] = t  # c answers t (a guest ordering from the waiter)
            elif other.target != c and soc is not None and soc.answer == st.verb:
                self.lead[c] = t  # c listens to t's presentation
        for c, st in self.cur.items():
            m = self.members[c]
            self.resume[c] = None
            if self._temporary(m, st) or c in self.lead or (c in self.stayed and self._chatting(st)):
                for prev, _ in reversed(runs[c][:-1]):
                    prev.act = self.match(m, prev)
                    if not self._temporary(m, prev) and not (prev.target and CHAR_RE.match(prev.target)):
                        self.resume[c] = prev  # (a conversation is not something to go back to)
                        break

    def allowed(self, c: str, verb: str) -> bool:
        """Whether ``c`` may begin a state with ``verb`` now (its script, scripts.toml)."""
        p = getattr(self, "progress", {}).get(c)
        return p is None or (p.allows(verb) and visits.party_allows(self, c, verb))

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

    def _around(self, c: str | None, st: St) -> str:
        """What changes around ``c`` this keyframe, as the setting of a state it holds
        (", while character_12 takes a phone call nearby"), or nothing."""
        planned = getattr(self, "_planned", {})
        area = self.world.objects[st.ref].area
        for o in sorted(planned, key=lambda x: int(x.rsplit("_", 1)[1])):
            ns, was = planned[o], self.cur.get(o)
            if o == c or was is None or ns.key() == was.key() or ns.target == c or ns.verb == st.verb:
                continue
            if self.world.objects[ns.ref].area == area:
                doing = gerund(ns.verb) + (f" with {ns.target}" if ns.target and CHAR_RE.match(ns.target) else "")
                return f", while {o} is {doing} nearby"
        return ""

    def _one_off(self, c: str) -> bool:
        """A one-keyframe act for someone (the cake brought, a gift handed over): it ends on time."""
        a = self.activity(self.cur[c].act)
        return a is not None and a.duration[1] <= 1 and a.kind in ("serve", "talk") and \
            bool(self.cur[c].target and CHAR_RE.match(self.cur[c].target))

    def _temporary(self, m: Member, st: St) -> bool:
        a = self.activity(st.act)
        if st.verb in self.answers and st.target and CHAR_RE.match(st.target):
            return True
        return a is not None and (a.away or bool(a.then) or a.name in self.then_targets)

    # --- one keyframe ----------------------------------------------------------------------------
    def solve(self, history: list[dict], indices: list[int]) -> list[dict]:
        """Keyframes ``indices`` after ``history`` (keyframes as in activity.json)."""
        rng = random.Random(f"vgact-activity:{self.seed}:{indices[0] if indices else 0}")
        self.rng = rng
        hist = list(history)
        out = []
        every = [m.id for m in self.cast.members]
        for t in indices:
            self.ids = list(every)
            self._rebuild(hist)
            self._starting = False
            if not hist:
                states = self._start(t)
            else:  # visitors who are away, leave or arrive are planned apart (activity/visits.py)
                states, arriving = visits.before_step(self, t, hist)
                states.update(self._step(t) if self.ids else {})
                visits.arrive(self, t, arriving, states)
            self.ids = list(every)
            kf = {"index": t, "states": [states[c].as_json(c) for c in self.ids]}
            out.append(kf)
            hist.append(kf)
        return out

    def _user_state(self, c: str, t: int) -> St | None:
        s = self.user_states.get(t)
        if s is None:
            return None
        return St.from_json({**s, "character": c})

    def _ledger(self, keep_resume: bool = True) -> Seats:
        led = Seats(self.world, sharing_rule(self.cast.members))
        for c, st in self.cur.items():
            if st.ref in self.world.objects:
                led.put(st.ref, st.pose, c)
        for m in self.cast.members:
            gone = self.cur.get(m.id)
            if gone is not None and gone.absent and gone.verb == visits.LEAVE:
                continue  # (a seat of someone who has left is free again)
            if m.home and m.home in self.world.objects:
                led.keep(m.home, m.role.home_pose if not m.user else "sitting", m.id)
        if keep_resume:
            for c, r in self.resume.items():
                if r is not None and r.ref in self.world.objects:
                    led.keep(r.ref, r.pose, c)
        return led

    def _start(self, t: int) -> dict[str, St]:
        """Keyframe ``t`` of a new activity: everyone at something of their role, near home."""
        self.cur, self.dwell, self.resume, self.lead, self.served = {}, {}, {}, {}, {}
        self.progress = {}
        self.done_once = set()
        self.had_service = set()
        self._starting = True
        led = self._ledger()
        new: dict[str, St] = {}
        users = [m for m in self.cast.members if m.user]
        for m in users:
            st = self._user_state(m.id, t)
            if st is not None:
                new[m.id] = st
                led.put(st.ref, st.pose, m.id)
        order = sorted((m for m in self.cast.members if not m.user),
                       key=lambda m: (not m.role.client, self.rng.random()))
        origin_pool = [o.name for o in self.world.objects.values()]
        where, door = self.world.entrance()
        away = visits.start(self, t)
        for m in order:
            if m.id in new or m.id in away:
                continue
            if m.arrives and self.world.entrances:  # a guest is outside yet: it comes in next keyframe
                new[m.id] = visits.invited(self, m)
                continue
            if m.arrives:  # (no way in known: the guest stands where the scene's edge is nearest)
                led.put(door, "standing", m.id)
                host = next((o.id for o in self.cast.members if o.party == m.party and not o.arrives), None)
                new[m.id] = St("standing", door, "arrive", None, f"arrives through {where} at {door}" +
                               (f" and looks for {host}, who invited them" if host else ""), "arrive")
                continue
            origin = m.home or self.rng.choice(origin_pool)
            done = False
            for name in visits.with_party(self, m, new, self.draw(self.repertoire(m, start=True))):
                got = self._realize(m, self.activity(name), origin, led, new, t, start=True)
                if got:
                    done = True
                    break
            if not done:
                new.update(self.idle(m, origin, led, new, start=True))
        new.update(away)
        for c in self.ids:
            if c not in new:  # a user without a state for the first keyframe: cannot happen (checked)
                raise RuntimeError(f"no state planned for {c} at keyframe {t}")
        return new

    def draw(self, weights: dict[str, float], exclude: set[str] = frozenset()) -> list[str]:
        """Activity names in a weighted random order without repetition."""
        items = [(a, w) for a, w in sorted(weights.items()) if a not in exclude and w > 0]
        out = []
        while items:
            total = sum(w for _, w in items)
            x = self.rng.random() * total
            for i, (a, w) in enumerate(items):
                x -= w
                if x <= 0 or i == len(items) - 1:
                    out.append(a)
                    items.pop(i)
                    break
        return out

    def hazard(self, c: str) -> float:
        a = self.activity(self.cur[c].act)
        lo, hi = a.duration if a else (1, 3)
        d = self.dwell.get(c, 1)
        if d < lo:
            return 0.0
        if d >= hi:
            return 1.0
        return 1.0 / (hi - d + 1)

    def _step(self, t: int) -> dict[str, St]:
        """Keyframe ``t`` after the keyframes rebuilt into ``self.cur``."""
        led = self._ledger()
        new: dict[str, St] = {}
        user_ids, user_moved, bumped = self._users(t, led, new)
        # 1. who wants to change: unlocked characters, by the hazard of their activity
        free = [c for c in self.ids if c not in new and c not in self.lead and c not in bumped]
        due = [c for c in free if self.hazard(c) >= 1.0]
        maybe = [c for c in free if c not in due and self.rng.random() < self.hazard(c)]
        self.rng.shuffle(due)
        self.rng.shuffle(maybe)
        n_free = len([c for c in self.ids if c not in user_ids])
        cap = max(1, int(math.floor(self.share * n_free)))
        # a short trip or a chain (the toilet, then the sink) ends on time; others may wait a keyframe
        trips = [c for c in due if self._temporary(self.members[c], self.cur[c]) or self._one_off(c)]
        self._calls = self._called(t, free)
        # (the staff go first, before the guest they are called to turns to something else)
        trips = [c for c in trips if c not in self._calls]
        due = self._calls + trips + [c for c in due if c not in trips and c not in self._calls]
        maybe = [c for c in maybe if c not in self._calls]
        wants = bumped + (due + maybe)[:max(cap, len(trips) + len(self._calls))]
        if not wants and not user_moved and free:
            longest = max(self.dwell.get(c, 1) for c in free)
            wants = [self.rng.choice([c for c in free if self.dwell.get(c, 1) == longest])]
        # 2. the user acted: someone answers; a scenario's celebration comes when it is due
        for u in user_moved:
            self._respond_to_user(u, new[u], led, new, t)
        self._celebrate(t, led, new)
        # 3. the ones who want to change
        for c in wants:
            if c in new:
                continue
            self._change(self.members[c], led, new, t)
        # 4. the ones tied to someone who changed
        for _ in range(2):
            for c, leader in list(self.lead.items()):
                if c in new or leader not in new:
                    continue
                ns = new[leader]
                still = ns.target == c or (ns.key() == self.cur[leader].key())
                if not still:
                    self._change(self.members[c], led, new, t, released_by=leader)
        # 5. the rest carry on
        self._planned = new
        for c in self.ids:
            if c not in new:
                st = self.cur[c]
                if st.target and st.target in self.cur and CHAR_RE.match(st.target) and c not in self.lead:
                    other = new.get(st.target)
                    if other is not None and other.target != c and other.key() != self.cur[st.target].key():
                        # the one they were with walked off: this ends too
                        self._change(self.members[c], led, new, t)
                        continue
                new[c] = replace(st, thought=self._keeps(st, c))
        if all(new[c].key() == self.cur[c].key() for c in self.ids):
            c = max((c for c in self.ids if c not in user_ids), key=lambda c: (self.dwell.get(c, 1), c), default=None)
            if c is not None:
                del new[c]
                self._change(self.members[c], led, new, t)
                new.setdefault(c, self.fallback(self.members[c], led, new))
                if new[c].key() == self.cur[c].key():  # (it chose what it was doing: wait instead)
                    new[c] = self.fallback(self.members[c], led, new)
        self._not_everyone(new, user_ids)
        for c in self.ids:
            if c not in user_ids and new[c].key() != self.cur[c].key():
                new[c] = self._after(c, new[c])
        return new

    def _users(self, t: int, led, new: dict[str, St]) -> tuple[list[str], list[str], list[str]]:
        """The user avatars' states at ``t`` (into ``new``): the users, those who moved or invite
        company, and the characters who make room where a user sat down."""
        user_ids = [m.id for m in self.cast.members if m.user]
        user_moved = []
        for u in user_ids:
            st = self._user_state(u, t) or replace(self.cur[u], thought=self._keeps(self.cur[u], u))
            if st.key() != self.cur[u].key():
                user_moved.append(u)
                led.drop(self.cur[u].ref, self.cur[u].pose, u)
                led.put(st.ref, st.pose, u)
            new[u] = st
        # the others answer a state that holds, too: two of them within two keyframes of its
        # start, and later someone comes over to an avatar nobody is with (every other keyframe)
        for u in user_ids:
            if u in user_moved:
                continue
            since, came = self.user_company(u)
            alone = not any(x.target == u for x in self.cur.values()) and not any(
                x.target == u for x in new.values())
            if (t - since <= 2 and len(came) < 2) or (alone and t % 2 == 1):
                user_moved.append(u)
        # 0. someone where the avatar just sat down makes room
        bumped = []
        for u in user_moved:
            us = new[u]
            if us.pose in ("sitting", "lying"):
                here = [c for c in self.ids if c not in new and self.cur[c].ref == us.ref and self.cur[c].pose == us.pose]
                if here and not led.free(us.ref, us.pose, "?"):
                    bumped += here
        return user_ids, user_moved, bumped

    def _not_everyone(self, new: dict[str, St], user_ids: list[str]) -> None:
        """With four or more characters, not all change at once: one whose change involves nobody
        else, and whose place is still free, carries on instead."""
        free = [c for c in self.ids if c not in user_ids]
        if len(free) < 4 or any(new[c].key() == self.cur[c].key() for c in free):
            return
        involved = {st.target for st in new.values()} | {self.cur[c].target for c in free}
        taken = {(new[x].ref, new[x].pose) for x in self.ids}
        for c in sorted(free, key=lambda c: (self.hazard(c), c)):
            st, before = new[c], self.cur[c]
            if c in involved or (st.target and CHAR_RE.match(st.target)) or self.hazard(c) >= 1.0:
                continue
            if (before.ref, before.pose) in taken and before.pose != "standing":
                continue
            new[c] = replace(before, thought=self._keeps(before, c))
            return
        for c in sorted(free):  # else a new conversation waits: both carry on with what they did
            o = new[c].target
            if not (o and CHAR_RE.match(o) and o in new and new[o].target == c) or o not in free:
                continue
            pair = (c, o)
            if any(self.hazard(x) >= 1.0 or (self.cur[x].target and CHAR_RE.match(self.cur[x].target)
                                             and self.cur[x].target not in pair) for x in pair):
                continue
            if any((self.cur[x].ref, self.cur[x].pose) in taken - {(new[y].ref, new[y].pose) for y in pair}
                   and self.cur[x].pose != "standing" for x in pair):
                continue
            for x in pair:
                new[x] = replace(self.cur[x], thought=self._keeps(self.cur[x], x))
            return

    def _after(self, c: str, st: St) -> St:
        """``st`` with what came before in its thought, where it names nothing of it yet (the
        walk names the place left; a reply names who asked)."""
        prev = self.cur[c]
        named = set(story.AREA_OR_NAME.findall(st.thought))
        if named & {prev.ref, prev.target} or (st.target and CHAR_RE.match(st.target)):
            return st
        if prev.verb in ("wait", "stand by", "sit") and prev.ref == st.ref:
            # (not "done waiting": the wait is not over, only dull; where names the seat it began on)
            return replace(st, thought=f"{st.thought}, tired of {gerund(prev.verb)}" + (f" on {prev.ref}" if prev.ref else ""))
        what = prev.target if prev.target else prev.ref
        return replace(st, thought=f"{st.thought}, done {gerund(prev.verb)} {'with' if CHAR_RE.match(what) else 'at'} {what}")

    def _keeps(self, st: St, c: str | None = None) -> str:
        """Why ``c`` holds its state one more keyframe, from the situation: the partner who is
        still at it, the party around, how long it has been going on."""
        if st.target and CHAR_RE.match(st.target):
            other = self.cur.get(st.target)
            prep = _WITH.get(st.verb, "with")
            who = f"{prep} {st.target}".strip() if prep else st.target
            act = self.activity(st.act) or self.activity(self.match(self.members[c], st) if c else None)
            if other is not None and act is not None and act.duration[1] <= 1 and act.kind in ("serve", "talk"):
                # (a cup brought, a gift handed over: done once; one stays on with them)
                return f"stays with {st.target} after {gerund(st.verb)}, while {st.target} is {gerund(other.verb)}"
            if other is not None and other.target == c and other.verb == st.verb:
                return f"goes on {gerund(st.verb)} {who}, who {third(other.verb)} back"
            if other is not None:
                return f"goes on {gerund(st.verb)} {who}, who is {gerund(other.verb)}"
        place = st.target or st.ref
        d = self.dwell.get(c, 1) + 1 if c else 2
        m = self.members.get(c) if c else None
        if m is not None and m.party:
            anchor = self.world.anchor(st.ref)
            now = {**self.cur, **getattr(self, "_planned", {})}
            mates = sorted(o.id for o in self.cast.members if o.id != c and o.party == m.party and o.id in now
                           and self.world.anchor(now[o.id].ref) == anchor)
            if mates:
                same = all(now[o].ref == st.ref for o in mates)  # (on the one sofa, not "at the tea table")
                where = f"on {st.ref}" if same and st.pose != "standing" else f"at {anchor}"
                return f"stays with {', '.join(mates[:3])} {where}, {gerund(st.verb)}"
        if st.verb in _STILL and d <= 2:
            return _STILL[st.verb] + self._around(c, st)
        if m is not None and m.home in (st.ref, place):
            own = "their own " + self.world.objects[self.world.anchor(m.home)].category.replace("_", " ")
            if d <= 2:
                return f"is still {gerund(st.verb)} at {own}" + self._around(c, st)
            return f"has been {gerund(st.verb)} at {own} for {d} keyframes" + self._around(c, st)
        return f"has been {gerund(st.verb)} at {place} for {d} keyframes"

    def _change(self, m: Member, led: Seats, new: dict[str, St], t: int, released_by: str | None = None) -> None:
        """Plan ``m``'s next state into ``new`` (and any partner's)."""
        c = m.id
        st = self.cur[c]
        led.drop(st.ref, st.pose, c)
        origin = st.ref
        a = self.activity(st.act)
        tries: list[str] = []
        if released_by is not None:
            la = self.activity(self.cur[released_by].act)
            if la is not None and la.client_then:
                tries.append(la.client_then)
        if a is not None and a.then and not released_by:
            tries.append(a.then)
        if st.verb in self.answers:
            tries += self.script_next(m)
        if c in getattr(self, "_calls", ()):
            tries += self._services(m)  # a guest waits: the waiter goes to them  # (served, one eats: the meal, not the phone call before it)
        resume = self.resume.get(c)
        if resume is not None and c in self.had_service and m.role.after and resume.act not in m.role.after:
            resume = None  # served and paid: no going back to the meal
        if resume is not None and (released_by or (a is not None and (a.away or a.name in self.then_targets)) or
                                   st.verb in self.answers or self._chatting(st)) and not tries:
            if self.go_back(m, resume, led, new):
                return
        for name in tries:
            if self._realize(m, self.activity(name), origin, led, new, t):
                return
        if resume is not None and self.go_back(m, resume, led, new):
            return
        trip = a is not None and (a.away or a.name in self.then_targets)
        if resume is None and (released_by or st.verb in self.answers or trip):
            for name, act in ((n, self.activity(n)) for n in self.draw(self.repertoire(m))):
                if act.where == "home" and act.kind == "use" and self._realize(m, act, origin, led, new, t):
                    new[c] = replace(new[c], thought="goes back: " + new[c].thought)
                    return
            if trip and m.home and m.home != st.ref and m.role.home_pose == "sitting" and \
                    self.go_back(m, St("sitting", m.home, "wait", None, "", None), led, new):
                return  # (back from the restroom to one's seat, to wait there)
        exclude = {st.act} if st.act else set()
        rep = self.repertoire(m)
        fresh = exclude | self.recent.get(c, set())
        order = self.draw(rep, fresh) if any(a not in fresh for a in rep) else []
        for name in order + [n for n in self.draw(rep, exclude) if n not in order]:
            act = self.activity(name)
            if act.kind == "station" and self.cur[c].act == name:
                continue
            if self._realize(m, act, origin, led, new, t):
                return
        new[c] = self.fallback(m, led, new)

    def _services(self, m: Member) -> list[str]:
        """``m``'s serve activities, the likeliest first."""
        rep = self.repertoire(m)
        return sorted((n for n in rep if self.activity(n).kind == "serve"), key=lambda n: (-rep[n], n))

    def _waiting(self, o: Member, a: Activity, t: int) -> bool:
        """Whether client ``o`` sits waiting for serve activity ``a``: its answer is the next step of
        the client's script (to order once the menu is read, to be brought the dishes once ordered)."""
        st = self.cur.get(o.id)
        if st is None or st.absent or st.pose == "standing" or o.id in self.lead or o.id in self.had_service:
            return False
        soc, p = self.kb.answer_of(a.verb), getattr(self, "progress", {}).get(o.id)
        if soc is None or not soc.answer or p is None or p.script is None:
            return False  # (unscripted guests, at a bar, are served as the staff see fit)
        step = p.script.step_of(soc.answer)
        if step is None or step.name in p.done or self.served.get(o.id, -99) >= t - 1 or not self.answer_allowed(o.id, a.verb):
            return False
        roles = set(a.partner_roles())
        if roles and o.role.key not in roles:
            return False
        kinds = {self.world.objects[self.world.anchor(st.ref)].kind, self.world.objects[st.ref].kind}
        return not a.client_at or bool(kinds & set(a.client_at))

    def _called(self, t: int, free: list[str]) -> list[str]:
        """Staff free to change who are not serving anyone while a client waits for one of their
        serve activities: one per waiting client, nearest first (a waiter standing by goes to a
        guest who has read the menu; a bartender to a guest at the bar)."""
        clients = [o for o in self.cast.members if o.role.client and not o.user]
        out, taken = [], set()
        for c in free:
            m = self.members[c]
            if m.role.client:
                continue
            acts = [self.activity(n) for n in self._services(m)]
            waiting = [o.id for o in clients if o.id not in taken and any(self._waiting(o, a, t) for a in acts)]
            if waiting:
                out.append(c)
                taken.add(min(waiting, key=lambda x: (self.cost(self.cur[c].ref, self.cur[x].ref), x)))
        return out

    def script_next(self, m: Member) -> list[str]:
        """Activities of ``m``'s repertoire that do a step of its script which it may begin now and
        has not done (after being served: eating), in the script's order."""
        p = getattr(self, "progress", {}).get(m.id)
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
        st = self.cur[m.id]
        verb = "wait" if st.verb != "wait" else ("phone" if st.pose != "lying" else "rest")
        led.put(st.ref, st.pose, m.id)
        return St(st.pose, st.ref, verb, None, f"{third(verb)} {'at' if st.pose == 'standing' else 'on'} {st.ref}",
                  None)

    def idle(self, m: Member, origin: str, led: Seats, new: dict[str, St], start: bool = False) -> dict[str, St]:
        """A plain state at ``origin`` or nearby (for the first keyframe when nothing else fits)."""
        o = self.world.objects[origin]
        pose = m.role.home_pose if origin == m.home else "standing"
        if not led.free(origin, pose, m.id, soft=True):
            pose = "standing"
        if pose == "sitting" and o.sit == 0 or pose == "lying" and o.lie == 0:
            pose = "standing"
        led.put(origin, pose, m.id)
        verb = {"sitting": "sit", "lying": "rest", "standing": "stand by"}[pose]
        return {m.id: St(pose, origin, verb, None, f"{third(verb.split()[0])}{' by' if verb == 'stand by' else ''} "
                         f"{'at' if pose == 'standing' else 'on'} {origin}")}

    def go_back(self, m: Member, back: St, led: Seats, new: dict[str, St]) -> bool:
        c = m.id
        target, verb = back.target, back.verb
        if not self.allowed(c, back.verb):
            # its script is past that step (the menu is read): back to the seat all the same, to wait
            if back.pose != "sitting" or back.ref == self.cur[c].ref or not self.allowed(c, "wait"):
                return False
            target, verb = None, "wait"
        if back.ref not in self.world.objects or not led.free(back.ref, back.pose, c, soft=True):
            return False
        act = self.activity(back.act) if back.act else None
        if act is not None and act.alone and self.used_with(target or back.ref, verb, new, c):
            return False  # someone else took the computer meanwhile
        if target and CHAR_RE.match(target):
            other = new.get(target) or self.cur.get(target)
            if other is None or (other.ref != back.ref and self.world.anchor(other.ref) != self.world.anchor(back.ref)) \
                    or target in self.lead or target in self.lead.values():
                return False  # the one to talk to is gone: do something else
        led.put(back.ref, back.pose, c)
        path = self.path(self.cur[c].ref, back.ref)
        if verb != back.verb:
            text = f"goes back to {back.ref} and {third(verb)}" if path else f"{third(verb)} again"
            new[c] = St(back.pose, back.ref, verb, target, text + path, None)
            return True
        what = f"{gerund(verb)}" + (f" with {target}" if target and CHAR_RE.match(target) else f" at {target}" if target else "")
        new[c] = St(back.pose, back.ref, verb, target, f"goes back to {what}{path}", back.act)
        return True

    def path(self, a: str | None, b: str) -> str:
        if self._starting or not a or a == b or a not in self.world.objects:
            return ""
        return "; " + self.world.path_text(a, b)

    # --- realizing an activity -----------------------------------------------------------------
    def _realize(self, m: Member, a: Activity | None, origin: str | None, led: Seats, new: dict[str, St], t: int,
                 start: bool = False, partner: str | None = None) -> bool:
        if a is None:
            return False
        if not self.allowed(m.id, a.verb) or not visits.party_free(self, m, a.verb, new):
            return False  # its script says not now (no meal before it is served, no second order)
        if m.party and (a.away or a.then) and a.kind == "use" and self._mate_away(m, a, new):
            return False  # (one of a party at a time slips out to the toilet)
        return KINDS[a.kind](self, Step(m, a, origin, led, new, t, start, partner))

    def _mate_away(self, m: Member, a: Activity, new: dict[str, St]) -> bool:
        """Whether someone of ``m``'s party is on the short trip ``a`` (or its follow-up) now."""
        trip = {a.name, a.then} - {""}
        for o in self.cast.members:
            if o.id != m.id and o.party == m.party:
                st = new.get(o.id) or self.cur.get(o.id)
                if st is not None and st.act in trip:
                    return True
        return False

    def pose_of(self, a: Activity, kind: str | None) -> tuple[str, bool, str]:
        """(pose, from a seat, target kind) of ``a`` at a category."""
        e = self.kb.categories.get(kind) if kind else None
        u = e.use(a.verb) if e else None
        if u is None and e is not None and a.pose:
            u = e.use(a.verb, a.pose)
        pose = a.pose or (u.pose if u else "standing")
        from_seat = bool(u and u.from_seat) or (pose == "sitting" and e is not None and e.sit == 0
                                                 and bool(e.reach or e.watch))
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
        if not m.party:
            return False
        anchor = self.world.anchor(place)
        for other in self.cast.members:
            if other.id == m.id or other.party != m.party:
                continue
            st = new.get(other.id) or self.cur.get(other.id)
            if st is not None and (st.ref == place or self.world.anchor(st.ref) == anchor):
                return True
        return False

    def in_use(self, name: str, new: dict[str, St]) -> bool:
        """Whether someone sits at, stands at or uses ``name`` (a table with guests)."""
        places = {name, *self.world.seats_of(name)}
        for c in self.ids:
            st = new.get(c) or self.cur.get(c)
            if st is not None and (st.ref in places or st.target == name):
                return True
        return False

    def used_with(self, name: str, verb: str, new: dict[str, St], but: str) -> bool:
        """Whether someone other than ``but`` does ``verb`` with ``name`` (a computer in use)."""
        for c in self.ids:
            st = new.get(c) or self.cur.get(c)
            if c != but and st is not None and st.verb == verb and name in (st.target, st.ref):
                return True
        return False

    def cost(self, origin: str | None, place: str) -> float:
        if origin is None or origin not in self.world.objects:
            return self.rng.random() * 10
        return self.world.walk(origin, place)

    def say(self, a: Activity, obj: str | None, partner: str | None = None) -> str:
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
        st = new.get(who) if (start and who in new) else self.cur.get(who)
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
            if o.id in self.lead or o.id in self.lead.values():
                continue  # busy answering someone, or someone answers them
            if not start and o.id in new:
                continue
            if start and o.id in new and new[o.id].target and CHAR_RE.match(new[o.id].target or ""):
                continue
            st = new.get(o.id) if start else self.cur.get(o.id)
            if st is None or st.absent or (a.kind == "talk" and a.pose and st.pose != a.pose):
                continue  # (a hand is lent to someone standing at a task, not to someone at dinner)
            if self.world.objects[st.ref].kind in PRIVATE_KINDS or (a.kind == "talk" and st.pose == "lying"):
                continue  # (nobody talks to someone on the toilet, in the shower, or lying in bed)
            if a.kind == "talk" and not start and self.hazard(o.id) <= 0 and self.cur[o.id].act is not None:
                continue  # who has just settled into something is not talked out of it at once
            if a.kind == "talk" and not start and CHAR_RE.match(self.cur[o.id].target or ""):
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
        head = options[:k]
        return self.rng.choices(head, weights=list(range(len(head), 0, -1)))[0]

    def beside(self, c: str, st: St, led: Seats) -> tuple[str, str] | None:
        """Where ``c`` goes to be with someone in state ``st``: a free seat beside them, else
        standing at their table, desk or seat."""
        if st.pose == "sitting":
            anchor = self.world.anchor(st.ref)
            seats = ([st.ref] if self.world.objects[st.ref].kind not in SEAT_KINDS_NOT_FOR_SITTING_AROUND else [])
            seats += [s for s in self.world.seats_of(anchor) if s != st.ref] if anchor != st.ref else []
            for s in seats:
                if self.world.objects[s].kind in SEAT_KINDS_NOT_FOR_SITTING_AROUND:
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
        for c in self.ids:
            if c == me:
                continue
            st = new.get(c) or self.cur.get(c)
            if st is not None and st.ref == anchor and st.pose == "standing" and st.target and CHAR_RE.match(st.target):
                a = self.activity(st.act)
                if a is None or a.kind != "serve":
                    continue
                other = (new.get(st.target) or self.cur.get(st.target)) if seat is not None else None
                if other is None or _apart(self.world.objects[seat].box, self.world.objects[other.ref].box) < SERVE_APART:
                    return True
        return False

    # --- a scenario's celebrant -----------------------------------------------------------------
    def _celebrate(self, t: int, led: Seats, new: dict[str, St]) -> None:
        """The brief's celebration as a plan: once the guests are in (keyframe 2 on), the
        celebrant sits down at a table with the party around (a meal); at the next keyframe
        someone of the house brings the cake there (once), and the celebrant blows out the candles."""
        hero = self.cast.celebrant
        cake = next((n for n in self.favour if self.kb.activities[n].kind == "serve"), None)
        if not hero or cake is None or cake in self.done_once or hero in new or t < 2:
            return
        if any(st.verb == "arrive" for st in self.cur.values()) or hero in self.lead or hero in self.lead.values():
            return
        a, hst = self.kb.activities[cake], self.cur[hero]
        anchor = self.world.anchor(hst.ref)
        if hst.pose == "sitting" and self.world.objects[anchor].kind in a.client_at:
            hosts = [m for m in self.cast.members if m.id != hero and not m.user and not m.role.client
                     and m.id not in new and m.id not in self.lead and m.id not in self.lead.values()]
            hosts.sort(key=lambda m: (self.world.anchor(self.cur[m.id].ref) == anchor,
                                      self.cost(self.cur[m.id].ref, anchor), m.id))
            for m in hosts[:4]:
                st = self.cur[m.id]
                led.drop(st.ref, st.pose, m.id)
                if self._realize(m, a, st.ref, led, new, t, partner=hero):
                    new[m.id] = replace(new[m.id], thought=f"it is {hero}'s birthday and {hero} sits at {anchor}: "
                                        + new[m.id].thought)
                    return
                led.put(st.ref, st.pose, m.id)
            return
        meals = [n for n in self.favour_all if self.kb.activities[n].kind == "group"
                 and set(self.kb.activities[n].at) & set(a.client_at)]
        m = self.members[hero]
        led.drop(hst.ref, hst.pose, hero)
        for name in meals:
            if self._realize(m, self.kb.activities[name], hst.ref, led, new, t):
                new[hero] = replace(new[hero], thought=f"sits down at the table for their birthday: {new[hero].thought}")
                return
        # no meal to gather (the table is full, a meal is on): a free seat at the table where
        # most of the party is, else at another one (the sofa by the tea table)
        tables = sorted(self.world.of_kind(*a.client_at),
                        key=lambda o: (-sum(self.world.anchor(x.ref) == o.name for x in self.cur.values()),
                                       self.cost(hst.ref, o.name), o.name))
        for g in tables:
            there = sum(self.world.anchor(x.ref) == g.name for x in self.cur.values())
            for seat in self.world.seats_of(g.name):
                if self.world.objects[seat].kind in SEAT_KINDS_NOT_FOR_SITTING_AROUND or not led.free(seat, "sitting", hero):
                    continue
                led.put(seat, "sitting", hero)
                new[hero] = St("sitting", seat, "sit", None, f"sits down at {g.name} for their birthday"
                               + (", where the party is" if there >= 2 else "") + self.path(hst.ref, seat), None)
                return
        led.put(hst.ref, hst.pose, hero)

    # --- the user --------------------------------------------------------------------------------
    def user_company(self, u: str) -> tuple[int, set[str]]:
        """The keyframe the user's current state began in, and who came to it since: turned to
        it, or came to its place (its sofa, its table) from elsewhere."""
        hist = getattr(self, "history", [])
        now = self.cur.get(u)
        if now is None or not hist:
            return (hist[-1]["index"] + 1 if hist else 0), set()
        since = hist[-1]["index"]
        for kf in reversed(hist):
            s = next((x for x in kf["states"] if x["character"] == u), None)
            if s is None or St.from_json(s).key() != now.key():
                break
            since = kf["index"]
        anchor = self.world.anchor(now.ref)
        first = next(kf for kf in hist if kf["index"] == since)
        there = {s["character"] for s in first["states"] if self.world.anchor(s["reference"]) == anchor}
        came = set()
        for kf in hist:
            if kf["index"] <= since:
                continue
            for s in kf["states"]:
                c = s["character"]
                if c != u and ((s["interaction"] or {}).get("target") == u or
                               (c not in there and self.world.anchor(s["reference"]) == anchor)):
                    came.add(c)
        return since, came

    def _user_seen(self, u: str, ust: St) -> str:
        """How the others see the user's avatar: ``character_0 lying on object_15-bed, resting``."""
        where = {"sitting": "sitting on", "lying": "lying on"}.get(ust.pose, "at")
        doing = gerund(ust.verb) if ust.verb else ""
        if ust.target and CHAR_RE.match(ust.target):
            doing += f" with {ust.target}"
        return f"{u} {where} {ust.ref}" + (f", {doing}" if doing and ust.verb not in ("sit", "stand by") else "")

    def _respond_to_user(self, u: str, ust: St, led: Seats, new: dict[str, St], t: int) -> None:
        """Someone answers what the user's avatar does (the next response, by someone who has
        not come yet)."""
        tgt = ust.target
        if tgt and CHAR_RE.match(tgt) and tgt in self.members and tgt not in new and not self.members[tgt].user \
                and math.isfinite(self.world.walk(self.cur[tgt].ref, ust.ref)):
            st = self.cur[tgt]
            soc = self.kb.answer_of(ust.verb)
            verb = soc.answer if soc and soc.answer else "talk"
            near = (self.world.objects[st.ref].area == self.world.objects[ust.ref].area or
                    self.world.objects[ust.ref].area in self.world.adjacent.get(self.world.objects[st.ref].area, ()))
            if near:
                led.put(st.ref, st.pose, tgt)
                new[tgt] = St(st.pose, st.ref, verb, u, f"turns to {u} and answers", None)
            else:
                led.drop(st.ref, st.pose, tgt)
                spot = self.beside(tgt, ust, led) or (st.ref, st.pose)
                led.put(spot[0], spot[1], tgt)
                new[tgt] = St(spot[1], spot[0], verb, u, f"goes over to {u}, who wants something" +
                              self.path(st.ref, spot[0]), None)
            return
        ref_kind = self.world.objects[ust.ref].kind
        fits = [r for r in self.stype.responses if (not r.when_at or ref_kind in r.when_at)
                and (not r.when_pose or ust.pose in r.when_pose)]
        came = self.user_company(u)[1] if ust.key() == self.cur[u].key() else set()
        k = len(came) % len(fits) if fits else 0
        anchor = self.world.anchor(ust.ref)
        for resp in fits[k:] + fits[:k]:
            a = self.activity(resp.activity)
            cands = [o for o in self.cast.members if o.role.key == resp.role and not o.user and o.id not in new
                     and o.id not in self.lead and o.id not in came]  # (staff busy with another guest may come next)
            if a.kind == "join":  # (who is there already does not come to join)
                cands = [o for o in cands if self.world.anchor(self.cur[o.id].ref) != anchor]
            # someone from elsewhere brings the tea; who sits beside the user may turn to talk
            cands.sort(key=lambda o: (a.kind == "serve" and self.world.anchor(self.cur[o.id].ref) == anchor,
                                      self.cost(self.cur[o.id].ref, ust.ref), o.id))
            for o in cands[:3]:
                st = self.cur[o.id]
                led.drop(st.ref, st.pose, o.id)
                if self._realize(o, a, st.ref, led, new, t, partner=u):
                    new[o.id] = replace(new[o.id], thought=f"sees {self._user_seen(u, ust)}: " + new[o.id].thought)
                    return
                led.put(st.ref, st.pose, o.id)


def summary(cast: Cast, guess: TypeGuess, brief_notes: Iterable[str], keyframes: list[dict], first: bool,
            before: dict | None = None) -> str:
    """The reasoner's thought for one chunk: scene type, cast, and how much changed per keyframe."""
    lines = ["Built-in reasoner (rule-based, from the knowledge base in vgact/knowledge/)."]
    if first:
        lines.append(f"Scene type: {guess.reason}.")
        for n in cast.notes:
            lines.append(f"Cast: {n}.")
        for n in brief_notes:
            lines.append(f"Brief: {n}.")
    prev = {s["character"]: state_key(s) for s in before["states"]} if before else None
    for kf in keyframes:
        now = {s["character"]: state_key(s) for s in kf["states"]}
        if prev is None:
            lines.append(f"Keyframe {kf['index']}: {len(now)} characters start.")
        else:
            moved = [c for c in now if prev.get(c) != now[c]]
            lines.append(f"Keyframe {kf['index']}: {len(moved)} of {len(now)} change ({', '.join(moved[:8])}"
                         f"{' ...' if len(moved) > 8 else ''}).")
        prev = now
    return "\n".join(lines)
