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

Its parts: the planning state (state.PlanState: who is where doing what since when, who is tied
to whom, who has been served) and the questions asked of it (planner.Planner, which the reasoner
is); one behaviour per kind of activity (behaviours.py); comings and goings (visits.py); the
user's avatar and a scenario's celebrant (company.py); the words of a held state (thoughts.py).
Behaviours, visits and the rest take the planner, never the reasoner.
"""

from __future__ import annotations

import math
import random
from dataclasses import replace
from typing import Iterable

from . import behaviours, company, groups, service, story, thoughts, visits
from .cast import Cast, Member, TypeGuess, sharing_rule
from .check import CHAR_RE, state_key
from .knowledge import Activity
from .kbtypes import SERVE, TALK
from .planner import Planner, with_party
from .seats import Seats
from .state import St, gerund, third


class Reasoner(Planner):
    """Plans keyframes for a cast in a world (see the module docstring): a :class:`Planner` that
    rebuilds its planning state from the keyframes so far and plans the next ones."""

    def _rebuild(self, history: list[dict]) -> None:
        self.s.history = history
        self.s.cur: dict[str, St] = {}
        self.s.dwell: dict[str, int] = {}
        self.s.resume: dict[str, St | None] = {}
        self.s.served: dict[str, int] = {}
        self.s.had_service: set[str] = set()
        runs = self._runs(history)
        script = {c: self.kb.script_for(self.members[c].role.scene_type, self.members[c].role.key) for c in self.s.ids}
        party = {c: self.members[c].party for c in self.s.ids}
        shared = story.party_steps(history, script.get, party.get)
        self.s.progress = {
            c: story.progress(script[c], story.runs_of(history, c), shared.get(party[c]), c) for c in self.s.ids
        }
        self.s.done_once = {
            n
            for n in self.favour
            for kf in history
            for s in kf["states"]
            if (s.get("interaction") or {}).get("verb") == self.kb.activities[n].verb
        }
        self.s.stayed: set[str] = set()
        self.s.recent: dict[str, set[str]] = {}
        for c in self.s.ids:
            # what one did lately is not what one does next (no tidying the table every third keyframe)
            # (seeing people again is fine: talks, service and group activities are not counted)
            self.s.recent[c] = {
                n
                for n in (self.match(self.members[c], x) for x, _ in runs[c][-4:-1])
                if n and self.activity(n).kind in ("use", "stay") and self.activity(n).target != "party"
            }
            if runs[c]:
                st, n = runs[c][-1]
                st.act = self.match(self.members[c], st)
                self.s.cur[c] = st
                self.s.dwell[c] = n
                if len(runs[c]) > 1 and runs[c][-2][0].ref == st.ref:
                    self.s.stayed.add(c)
                if len(runs[c]) > 2 and runs[c][-3][0].key() == st.key() and runs[c][-2][1] == 1:
                    self.s.dwell[c] += runs[c][-3][1]  # (back to the meal after a word: it has lasted that long)
                self.s.dwell[c] = groups.meal_dwell(self, runs[c], self.s.dwell[c])
        self.s.lead: dict[str, str] = self._leads()
        for c, st in self.s.cur.items():
            m = self.members[c]
            self.s.resume[c] = None
            if self._temporary(m, st) or c in self.s.lead or (c in self.s.stayed and self._chatting(st)):
                for prev, _ in reversed(runs[c][:-1]):
                    prev.act = self.match(m, prev)
                    if groups.eaten(self, prev, sum(k for x, k in runs[c] if x.key() == prev.key())):
                        continue  # (a meal eaten, words between counted: nothing to go back to)
                    if groups.put_off(self, prev, lambda c=c: self.meals_of(c)):
                        break  # (what the clock puts off now, after the meal: no cooking once dinner is eaten)
                    if not self._temporary(m, prev) and not (prev.target and CHAR_RE.match(prev.target)):
                        self.s.resume[c] = prev  # (a conversation is not something to go back to)
                        break

    def _runs(self, history: list[dict]) -> dict[str, list[tuple[St, int]]]:
        """Each character's runs of one state (the state, its keyframes) through ``history``; notes who was served."""
        runs: dict[str, list[tuple[St, int]]] = {c: [] for c in self.s.ids}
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
                if t and CHAR_RE.match(t) and st.verb in {x for x, soc in self.kb.social.items() if soc.serves}:
                    self.s.served[t] = kf["index"]
                if st.verb in self.done_verbs:
                    self.s.had_service.add(c)
                if st.verb in self.answers and st.verb != self.kb.engine.talk and st.pose == "sitting":
                    o = self.world.objects.get(st.ref)
                    if o is not None and o.kind in self.kb.kinds("service"):
                        self.s.had_service.add(c)
        return runs

    def _leads(self) -> dict[str, str]:
        """Who follows whom in the current states: one answering another, one listening to a presentation."""
        lead: dict[str, str] = {}
        for c, st in self.s.cur.items():
            t = st.target
            if not (t and t in self.s.cur and CHAR_RE.match(t)):
                continue
            other = self.s.cur[t]
            soc = self.kb.answer_of(other.verb)
            if other.target == c and soc is not None and soc.answer == st.verb and st.verb != other.verb:
                lead[c] = t  # c answers t (a guest ordering from the waiter)
            elif other.target != c and soc is not None and soc.answer == st.verb:
                lead[c] = t  # c listens to t's presentation
        return lead

    def _one_off(self, c: str) -> bool:
        """A one-keyframe act for someone (the cake brought, a gift handed over): it ends on time."""
        a = self.activity(self.s.cur[c].act)
        return (
            a is not None
            and a.duration[1] <= 1
            and a.kind in (SERVE, TALK)
            and bool(self.s.cur[c].target and CHAR_RE.match(self.s.cur[c].target))
        )

    def solve(self, history: list[dict], indices: list[int]) -> list[dict]:
        """Keyframes ``indices`` after ``history`` (keyframes as in activity.json)."""
        rng = random.Random(f"vgact-activity:{self.seed}:{indices[0] if indices else 0}")
        self.s.rng = rng
        hist = list(history)
        out = []
        every = [m.id for m in self.cast.members]
        for t in indices:
            self.s.ids = list(every)
            self.s.index = t  # (the clock's keyframe: planner.repertoire)
            self._rebuild(hist)
            self.s.starting = False
            if not hist:
                states = self._start(t)
            else:  # visitors who are away, leave or arrive are planned apart (activity/visits.py)
                states, arriving = visits.before_step(self, t, hist)
                states.update(self._step(t) if self.s.ids else {})
                visits.arrive(self, t, arriving, states)
            self.s.ids = list(every)
            kf = {"index": t, "states": [states[c].as_json(c) for c in self.s.ids]}
            out.append(kf)
            hist.append(kf)
        return out

    def _ledger(self, keep_resume: bool = True) -> Seats:
        led = Seats(self.world, sharing_rule(self.cast.members))
        for c, st in self.s.cur.items():
            if st.ref in self.world.objects:
                led.put(st.ref, st.pose, c)
        for m in self.cast.members:
            gone = self.s.cur.get(m.id)
            if gone is not None and gone.absent and gone.verb == visits.LEAVE:
                continue  # (a seat of someone who has left is free again)
            if m.home and m.home in self.world.objects:
                led.keep(m.home, m.role.home_pose if not m.user else "sitting", m.id)
        if keep_resume:
            for c, r in self.s.resume.items():
                if r is not None and r.ref in self.world.objects:
                    led.keep(r.ref, r.pose, c)
        return led

    def _start(self, t: int) -> dict[str, St]:
        """Keyframe ``t`` of a new activity: everyone at something of their role, near home."""
        self.s.cur, self.s.dwell, self.s.resume, self.s.lead, self.s.served = {}, {}, {}, {}, {}
        self.s.progress = {}
        self.s.done_once = set()
        self.s.had_service = set()
        self.s.starting = True
        led = self._ledger()
        new: dict[str, St] = {}
        users = [m for m in self.cast.members if m.user]
        for m in users:
            st = self.user_state(m.id, t)
            if st is not None:
                new[m.id] = st
                led.put(st.ref, st.pose, m.id)
        order = sorted(
            (m for m in self.cast.members if not m.user), key=lambda m: (not m.role.client, self.s.rng.random())
        )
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
                new[m.id] = St(
                    "standing",
                    door,
                    self.kb.arrival.verb,
                    None,
                    f"arrives through {where} at {door}" + (f" and looks for {host}, who invited them" if host else ""),
                    self.kb.arrival.name,
                )
                continue
            origin = m.home or self.s.rng.choice(origin_pool)
            done = False
            for name in with_party(self, m, new, self.draw(self.repertoire(m, start=True))):
                got = self._realize(m, self.activity(name), origin, led, new, t, start=True)
                if got:
                    done = True
                    break
            if not done:
                new.update(self.idle(m, origin, led, new, start=True))
        new.update(away)
        groups.settle(self, new, led, {m.id for m in users})
        for c in self.s.ids:
            if c not in new:  # a user without a state for the first keyframe: cannot happen (checked)
                raise RuntimeError(f"no state planned for {c} at keyframe {t}")
        return new

    def _step(self, t: int) -> dict[str, St]:
        """Keyframe ``t`` after the keyframes rebuilt into ``self.s.cur``."""
        led = self._ledger()
        new: dict[str, St] = {}
        user_ids, user_moved, bumped = company.users(self, t, led, new)
        # 1. who wants to change: unlocked characters, by the hazard of their activity
        free = [c for c in self.s.ids if c not in new and c not in self.s.lead and c not in bumped]
        due = [c for c in free if self.hazard(c) >= 1.0]
        maybe = [c for c in free if c not in due and self.s.rng.random() < self.hazard(c)]
        self.s.rng.shuffle(due)
        self.s.rng.shuffle(maybe)
        n_free = len([c for c in self.s.ids if c not in user_ids])
        cap = max(1, int(math.floor(self.share * n_free)))
        # a short trip or a chain (the toilet, then the sink) ends on time; others may wait a keyframe
        trips = [
            c
            for c in due
            if self._temporary(self.members[c], self.s.cur[c]) or self._one_off(c) or groups.eaten_long(self, c)
        ]
        self.s.calls = self._called(t, free)
        # (the staff go first, before the guest they are called to turns to something else)
        trips = [c for c in trips if c not in self.s.calls]
        due = self.s.calls + trips + [c for c in due if c not in trips and c not in self.s.calls]
        maybe = [c for c in maybe if c not in self.s.calls]
        wants = bumped + service.staff_first(self, (due + maybe)[: max(cap, len(trips) + len(self.s.calls))], t)
        if not wants and not user_moved and free and not groups.table_talk(self, free, led, new):
            longest = max(self.s.dwell.get(c, 1) for c in free)
            wants = [self.s.rng.choice([c for c in free if self.s.dwell.get(c, 1) == longest])]
        # 2. the user acted: someone answers; a scenario's celebration comes when it is due
        for u in user_moved:
            company.respond_to_user(self, u, new[u], led, new, t)
        company.celebrate(self, t, led, new)
        # 3. the ones who want to change
        for c in wants:
            if c in new:
                continue
            self._change(self.members[c], led, new, t)
        # 4. the ones tied to someone who changed
        for _ in range(2):
            for c, leader in list(self.s.lead.items()):
                if c in new or leader not in new:
                    continue
                ns = new[leader]
                still = ns.target == c or (ns.key() == self.s.cur[leader].key())
                if not still:
                    self._change(self.members[c], led, new, t, released_by=leader)
        # 5. the rest carry on
        self.s.planned = new
        for c in self.s.ids:
            if c not in new:
                st = self.s.cur[c]
                if st.target and st.target in self.s.cur and CHAR_RE.match(st.target) and c not in self.s.lead:
                    other = new.get(st.target)
                    if other is not None and other.target != c and other.key() != self.s.cur[st.target].key():
                        # the one they were with walked off: this ends too
                        self._change(self.members[c], led, new, t)
                        continue
                new[c] = replace(st, thought=thoughts.keeps(self, st, c))
        if all(new[c].key() == self.s.cur[c].key() for c in self.s.ids):
            c = max(
                (c for c in self.s.ids if c not in user_ids), key=lambda c: (self.s.dwell.get(c, 1), c), default=None
            )
            if c is not None:
                del new[c]
                self._change(self.members[c], led, new, t)
                new.setdefault(c, self.fallback(self.members[c], led, new))
                if new[c].key() == self.s.cur[c].key():  # (it chose what it was doing: wait instead)
                    new[c] = self.fallback(self.members[c], led, new)
        self._not_everyone(new, user_ids)
        groups.settle(self, new, led, set(user_ids))  # (a group activity at one place: activity/groups.py)
        for c in self.s.ids:
            if c not in user_ids and new[c].key() != self.s.cur[c].key():
                new[c] = thoughts.after(self, c, new[c])
        return new

    def _not_everyone(self, new: dict[str, St], user_ids: list[str]) -> None:
        """With four or more characters, not all change at once: one whose change involves nobody
        else, and whose place is still free, carries on instead."""
        free = [c for c in self.s.ids if c not in user_ids]
        if len(free) < 4 or any(new[c].key() == self.s.cur[c].key() for c in free):
            return
        involved = {st.target for st in new.values()} | {self.s.cur[c].target for c in free} | groups.leaders(new)
        taken = {(new[x].ref, new[x].pose) for x in self.s.ids}
        for c in sorted(free, key=lambda c: (self.hazard(c), c)):
            st, before = new[c], self.s.cur[c]
            if c in involved or (st.target and CHAR_RE.match(st.target)) or self.hazard(c) >= 1.0:
                continue
            if (before.ref, before.pose) in taken and before.pose != "standing":
                continue
            new[c] = replace(before, thought=thoughts.keeps(self, before, c))
            return
        for c in sorted(free):  # else a new conversation waits: both carry on with what they did
            o = new[c].target
            if not (o and CHAR_RE.match(o) and o in new and new[o].target == c) or o not in free:
                continue
            pair = (c, o)
            if any(
                self.hazard(x) >= 1.0
                or (self.s.cur[x].target and CHAR_RE.match(self.s.cur[x].target) and self.s.cur[x].target not in pair)
                for x in pair
            ):
                continue
            if any(
                (self.s.cur[x].ref, self.s.cur[x].pose) in taken - {(new[y].ref, new[y].pose) for y in pair}
                and self.s.cur[x].pose != "standing"
                for x in pair
            ):
                continue
            for x in pair:
                new[x] = replace(self.s.cur[x], thought=thoughts.keeps(self, self.s.cur[x], x))
            return

    def _change(self, m: Member, led: Seats, new: dict[str, St], t: int, released_by: str | None = None) -> None:
        """Plan ``m``'s next state into ``new`` (and any partner's)."""
        c = m.id
        st = self.s.cur[c]
        led.drop(st.ref, st.pose, c)
        origin = st.ref
        a = self.activity(st.act)
        tries: list[str] = []
        if released_by is not None:
            la = self.activity(self.s.cur[released_by].act)
            if la is not None and la.client_then:
                tries.append(la.client_then)
        if a is not None and a.then and not released_by:
            tries.append(a.then)
        if a is not None and a.name in self.fetched_for and not released_by:
            tries.append(self.fetched_for[a.name])  # (back with the book: to read it)
        if st.verb in self.answers:
            tries += self.script_next(m)
        tries += service.on_change(self, m, t)  # a guest waits: the waiter goes to them, the longest-waiting first
        tries += groups.meal_ready(self, m) + groups.to_the_meal(self, m, new)  # (dinner served; one who missed it)
        resume = self.s.resume.get(c)
        if resume is not None and c in self.s.had_service and m.role.after and resume.act not in m.role.after:
            resume = None  # served and paid: no going back to the meal
        if (
            resume is not None
            and (
                released_by
                or (a is not None and (a.away or a.name in self.then_targets))
                or st.verb in self.answers
                or self._chatting(st)
            )
            and not tries
        ):
            if self.go_back(m, resume, led, new):
                return
        for name in tries:
            if self._realize(m, self.activity(name), origin, led, new, t):
                return
        if resume is not None and self.go_back(m, resume, led, new):
            return
        trip = a is not None and (a.away or a.name in self.then_targets)
        if resume is None and (released_by or st.verb in self.answers or trip):
            for _name, act in ((n, self.activity(n)) for n in self.draw(self.repertoire(m))):
                if act.where == "home" and act.kind == "use" and self._realize(m, act, origin, led, new, t):
                    new[c] = replace(new[c], thought="goes back: " + new[c].thought)
                    return
            if (
                trip
                and m.home
                and m.home != st.ref
                and m.role.home_pose == "sitting"
                and self.go_back(m, St("sitting", m.home, self.kb.engine.wait, None, "", None), led, new)
            ):
                return  # (back from the restroom to one's seat, to wait there)
        exclude = {st.act} if st.act else set()
        rep = self.repertoire(m)
        fresh = exclude | self.s.recent.get(c, set())
        order = self.draw(rep, fresh) if any(a not in fresh for a in rep) else []
        for name in order + [n for n in self.draw(rep, exclude) if n not in order]:
            act = self.activity(name)
            if act.kind == "station" and self.s.cur[c].act == name:
                continue
            if self._realize(m, act, origin, led, new, t):
                return
        new[c] = self.fallback(m, led, new)

    def _called(self, t: int, free: list[str]) -> list[str]:
        """Staff free to change called to the clients waiting for them, first come, first served
        (activity/service.py)."""
        return service.calls(self, t, free)

    def go_back(self, m: Member, back: St, led: Seats, new: dict[str, St]) -> bool:
        """Send ``m`` back to ``back`` (the seat or task it left for a short trip or a word); True when it went."""
        c = m.id
        target, verb = back.target, back.verb
        if not self.allowed(c, back.verb):
            # its script is past that step (the menu is read): back to the seat all the same, to wait
            if back.pose != "sitting" or back.ref == self.s.cur[c].ref or not self.allowed(c, self.kb.engine.wait):
                return False
            target, verb = None, self.kb.engine.wait
        if back.ref not in self.world.objects or not led.free(back.ref, back.pose, c, soft=True):
            return False
        act = self.activity(back.act) if back.act else None
        if act is not None and act.alone and self.used_with(target or back.ref, verb, new, c):
            return False  # someone else took the computer meanwhile
        if target and CHAR_RE.match(target):
            other = new.get(target) or self.s.cur.get(target)
            if (
                other is None
                or (other.ref != back.ref and self.world.anchor(other.ref) != self.world.anchor(back.ref))
                or target in self.s.lead
                or target in self.s.lead.values()
            ):
                return False  # the one to talk to is gone: do something else
        led.put(back.ref, back.pose, c)
        path = self.path(self.s.cur[c].ref, back.ref)
        if verb != back.verb:
            text = f"goes back to {back.ref} and {third(verb)}" if path else f"{third(verb)} again"
            new[c] = St(back.pose, back.ref, verb, target, text + path, None)
            return True
        what = f"{gerund(verb)}" + (
            f" with {target}" if target and CHAR_RE.match(target) else f" at {target}" if target else ""
        )
        new[c] = St(back.pose, back.ref, verb, target, f"goes back to {what}{path}", back.act)
        return True

    def _realize(
        self,
        m: Member,
        a: Activity | None,
        origin: str | None,
        led: Seats,
        new: dict[str, St],
        t: int,
        start: bool = False,
        partner: str | None = None,
    ) -> bool:
        """Plan ``m`` doing ``a`` into ``new`` (behaviours.realize)."""
        return behaviours.realize(self, m, a, origin, led, new, t, start, partner)


def summary(
    cast: Cast,
    guess: TypeGuess,
    brief_notes: Iterable[str],
    keyframes: list[dict],
    first: bool,
    before: dict | None = None,
) -> str:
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
            lines.append(
                f"Keyframe {kf['index']}: {len(moved)} of {len(now)} change ({', '.join(moved[:8])}"
                f"{' ...' if len(moved) > 8 else ''})."
            )
        prev = now
    return "\n".join(lines)
