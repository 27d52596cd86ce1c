"""Shared activities are shared: a group activity (a family meal, a meeting, a game) has one place
and one set of members in a keyframe.

The behaviours plan a group where its leader chooses (behaviours.group); these checks keep what
they planned whole once the rest of the keyframe is planned:

* :func:`where_held`: a party that is doing a group activity already (at the table it sat down
  at) is joined there, not gathered again at another table of the house;
* :func:`meal_table`: one who eats on its own eats at the table of its household's meal (held
  now, else the last one), not at another table of the house;
* :func:`to_the_meal`: one who misses the start of its household's meal and chooses what to do
  next while the household still eats goes to eat with them;
* :func:`meal_ready`: one who ends the cooking at the meal's time calls the household to it
  (clock.toml ``serves``), unless the household has eaten;
* :func:`gather`: when its household's meal is held, each member free to come (not asleep or
  lying down, not in a private room or on a short trip, not fed already, not the user's avatar,
  not a guest nor one with a guest) comes to its table, where there is a seat;
* :func:`leaders`: those whom others joined in this keyframe (a leader whose members sat down to
  its meal carries it out: it is not the one kept at what it did before);
* :func:`settle`: after the keyframe is planned, members of one party doing a group activity's
  verb at different places go to the place most of them use (a free seat there), or do something
  else; a "joins X" names someone doing it there (X, else another member), or nobody.

Which activities are group activities comes from the knowledge base (activities.toml ``kind``);
nothing here names one.
"""

from __future__ import annotations

import re
from dataclasses import replace

from . import clock as clockmod
from .check import CHAR_RE
from .planner import Planner
from .seats import Seats
from .state import St, third

_JOINS = re.compile(r"^joins (character_[0-9]+): ")


def group_verbs(r: Planner) -> frozenset[str]:
    """The verbs of the knowledge base's group activities (a family meal's eating)."""
    return frozenset(a.verb for a in r.kb.activities.values() if a.kind == "group")


def place_of(r: Planner, st: St) -> str | None:
    """Where a state does its activity: its target object, else what its seat serves."""
    if st.target and not CHAR_RE.match(st.target) and st.target in r.world.objects:
        return st.target
    return r.world.anchor(st.ref) if st.ref in r.world.objects else None


def _held(r: Planner, party: str | None, verb: str, new: dict[str, St], skip: str) -> dict[str, list[str]]:
    """Place -> the members of ``party`` doing ``verb`` there now (planned, else carrying on)."""
    out: dict[str, list[str]] = {}
    if not party:
        return out
    for o in r.cast.members:
        if o.id == skip or o.party != party or o.user:
            continue
        st = new.get(o.id) or (None if r.s.starting else r.s.cur.get(o.id))
        if st is None or st.absent or st.verb != verb:
            continue
        p = place_of(r, st)
        if p is not None:
            out.setdefault(p, []).append(o.id)
    return out


def where_held(r: Planner, m, a, new: dict[str, St], cands: list) -> list:
    """``cands`` (objects of a group activity ``a``), only the one where ``m``'s party does it
    already when it does (the family meal is at that table), else all."""
    held = _held(r, m.party, a.verb, new, m.id)
    if not held:
        return cands
    main = max(held, key=lambda p: (len(held[p]), p))
    return [o for o in cands if o.name == main]


def meal_table(r: Planner, m, a, new: dict[str, St], cands: list) -> list:
    """``cands`` (objects of ``a``, a meal of the clock that a group activity eats too), only the
    table where ``m``'s household eats now, else where it ate last (one who missed the family meal
    eats at its table, not alone at another), where that is one of them; none while the household
    has not eaten and another of it is here (it eats together first: the group meal); else all."""
    if not m.party or a.name not in clockmod.meal_activities() or a.verb not in group_verbs(r):
        return cands
    held = _held(r, m.party, a.verb, new, m.id)
    for kf in reversed(r.s.history):
        if held:
            break
        for s in kf["states"]:
            o = r.members.get(s["character"])
            st = St.from_json(s)
            p = place_of(r, st) if o is not None and o.party == m.party and st.verb == a.verb else None
            if p is not None:
                held.setdefault(p, []).append(o.id)
    if not held:  # (nobody of the household has eaten yet: it eats together, not one by one)
        return [] if _household_here(r, m, new) else cands
    main = max(held, key=lambda p: (len(held[p]), p))
    return [o for o in cands if o.name == main] or cands


def _household_here(r: Planner, m, new: dict[str, St]) -> bool:
    """Whether another of ``m``'s household (not a client, not the user's avatar) is in the scene."""
    for o in r.cast.members:
        st = new.get(o.id) or (None if r.s.starting else r.s.cur.get(o.id))
        if o.id != m.id and o.party == m.party and not o.user and not o.role.client:
            if st is None or not st.absent:
                return True
    return False


def to_the_meal(r: Planner, m, new: dict[str, St]) -> list[str]:
    """The clock's meals of ``m``'s repertoire (its own, not the group's gathering) that ``m``,
    choosing what to do next, goes to eat at its household's table while the household eats there
    (it is a meal time of a group meal, and ``m`` has not eaten): the likeliest first."""
    if not m.party:
        return []
    rep, meals = r.repertoire(m), clockmod.meal_activities()
    out: list[str] = []
    for g in (x for x in r.kb.activities.values() if x.kind == "group" and x.name in meals):
        if clockmod.factor(r.clock, g.name, r.s.index, lambda: r.meals_of(m.id)) <= 1.0:
            continue
        if _held(r, m.party, g.verb, new, m.id):
            out += [n for n in rep if n in meals and n != g.name and r.activity(n).verb == g.verb]
    return sorted(set(out), key=lambda n: (-rep[n], n))


def meal_ready(r: Planner, m) -> list[str]:
    """The group meal ``m`` calls its household to as it ends what it did (the cooking: clock.toml
    ``serves``) while the meal's time favours it and nobody of the household has eaten; else []."""
    st = r.s.cur.get(m.id)
    g = r.activity(clockmod.serves(st.act if st is not None else None))
    if not m.party or g is None or g.kind != "group" or g.name not in r.repertoire(m, timed=False):
        return []
    if clockmod.factor(r.clock, g.name, r.s.index) <= 1.0:
        return []
    party = {o.id for o in r.cast.members if o.party == m.party}
    return [] if any(r.meals_of(c)[0] for c in sorted(party)) else [g.name]


def _free_to_come(r: Planner, c: str, a, new: dict[str, St]) -> bool:
    """Whether ``c`` comes to its household's meal ``a`` now (see :func:`gather`)."""
    st = new.get(c) or r.s.cur.get(c)
    m = r.members[c]
    if st is None or st.absent or st.verb == a.verb or st.pose == "lying" or m.user or m.role.client or m.arrives:
        return False  # (a guest is asked to the table by its hosts, not gathered as one of the household)
    o = r.world.objects.get(st.ref)
    now = r.activity(st.act)
    if (o is not None and o.kind in r.kb.kinds("private")) or (now is not None and (now.away or now.then)):
        return False
    for y, ys in new.items():  # (one with a guest stays with the guest: the hosts greet who comes in)
        if y == st.target or (ys.target == c and y != c):
            o = r.members.get(y)
            if o is None or o.role.client or o.arrives:
                return False
    return clockmod.factor(r.clock, a.name, r.s.index, lambda: r.meals_of(c)) > 1.0


def gather(r: Planner, new: dict[str, St], led: Seats, fixed: set[str] = frozenset()) -> None:
    """Each household whose meal of the clock is held now: its members free to come go to its
    table where it has a free seat (dinner is served: the one watching tv comes too)."""
    meals, done = clockmod.meal_activities(), set()
    for c in sorted(new):
        st, m = new[c], r.members.get(c)
        a = r.activity(st.act) if m is not None and m.party and not st.absent else None
        if a is None or a.kind != "group" or a.name not in meals or (m.party, a.name) in done:
            continue
        done.add((m.party, a.name))
        held = _held(r, m.party, a.verb, new, "")
        if not held:
            continue
        main = max(held, key=lambda p: (len(held[p]), p))
        for o in r.cast.members:
            if o.party != m.party or o.id in fixed or not _free_to_come(r, o.id, a, new):
                continue
            if not any(_seat_ok(r, x, o.id, new, led) for x in r.world.seats_of(main)):
                break
            talked = [y for y, s in new.items() if y != o.id and s.target == o.id]
            _move(r, o.id, main, sorted(held[main], key=lambda x: bool(_JOINS.match(new[x].thought or ""))), new, led)
            for y in talked:  # (one talking to it comes too, else stops talking)
                if y not in fixed and new[y].verb != a.verb and not r.s.starting:
                    if _free_to_come(r, y, a, new) and any(_seat_ok(r, x, y, new, led) for x in r.world.seats_of(main)):
                        _move(r, y, main, held[main], new, led)
                    else:
                        ys, e = new[y], r.kb.engine
                        verb = e.wait if ys.pose != "lying" else e.rest
                        on = "at" if ys.pose == "standing" else "on"
                        new[y] = St(ys.pose, ys.ref, verb, None, f"{third(verb)} {on} {ys.ref}", None)


def table_talk(r: Planner, free: list[str], led: Seats, new: dict[str, St]) -> bool:
    """When every one of ``free`` sits at a meal of the clock it has not eaten to its shortest
    duration, the keyframe's change is a word across the table (one of them talks to a tablemate
    and goes on eating after), not one getting up from dinner; True when it planned one."""
    mates: dict[str, list[str]] = {}
    for c in free:
        st, a = r.s.cur[c], r.activity(r.s.cur[c].act)
        if a is None or a.name not in clockmod.meal_activities() or r.s.dwell.get(c, 1) >= a.duration[0]:
            return False
        mates[c] = [o for o in free if o != c and place_of(r, r.s.cur[o]) == place_of(r, st)]
    talkers = sorted(c for c in mates if mates[c])
    if not talkers:
        return False
    c = r.s.rng.choice(talkers)
    st, o = r.s.cur[c], r.s.rng.choice(mates[c])
    talk = r.kb.engine.talk
    new[c] = St(st.pose, st.ref, talk, o, f"{third(talk)} with {o} over the meal", None)
    led.put(st.ref, st.pose, c)
    return True


def meal_dwell(r: Planner, runs: list[tuple[St, int]], dwell: int) -> int:
    """How long the last of ``runs`` (a character's runs of one state) has lasted: at a meal of
    the clock, every keyframe of it so far, the words and trips between counted out (one back at
    dinner after a talk finishes it, not a second one); else ``dwell``."""
    st = runs[-1][0]
    a = r.activity(st.act)
    if a is None or a.name not in clockmod.meal_activities():
        return dwell
    return max(dwell, sum(n for x, n in runs if x.key() == st.key()))


def eaten_long(r: Planner, c: str) -> bool:
    """Whether ``c`` has sat at a meal of the clock for its longest duration: it gets up on time,
    as one back from a trip does (nobody sits at dinner for an hour and a half)."""
    a = r.activity(r.s.cur[c].act)
    return a is not None and a.name in clockmod.meal_activities() and r.s.dwell.get(c, 1) >= a.duration[1]


def eaten(r: Planner, st: St, n: int) -> bool:
    """Whether ``st``, done for ``n`` keyframes, is a meal of the clock eaten (its shortest
    duration): nothing to go back to after a trip or a word (no second helping an hour on)."""
    a = r.activity(st.act)
    return a is not None and a.name in clockmod.meal_activities() and n >= a.duration[0]


def put_off(r: Planner, st: St, meals) -> bool:
    """Whether ``st`` is what the clock puts off now that its character has eaten (``meals``: its
    (had a meal, anyone has), as planner.meals_of): no going back to the cooking after dinner (a
    meal itself is not: see :func:`eaten`), nor to what one does once (clock.toml ``once``)."""
    a = r.activity(st.act)
    if a is None or a.name in clockmod.meal_activities():
        return False  # (a meal left for a trip is gone back to, unless eaten to its end: eaten)
    f = clockmod.factor(r.clock, a.name, r.s.index, meals)
    if f <= 0 and clockmod.table().hours.get(a.name, clockmod.Hours(())).once:
        return True  # (what one does once is done: no going back to the fridge after a word)
    return meals()[0] and f < 1.0


def willing(r: Planner, a, pool: list[str]) -> list[str]:
    """Those of ``pool`` whom the clock lets do group activity ``a`` now (nobody sits down to a
    second dinner)."""
    return [o for o in pool if clockmod.factor(r.clock, a.name, r.s.index, lambda o=o: r.meals_of(o)) > 0]


def not_leading(r: Planner, new: dict[str, St], options: list[str]) -> list[str]:
    """``options`` (partners to go and talk to) but those who lead a group now (a presenter whom
    a meeting listens to is not drawn into a chat)."""
    busy = leaders(new)
    for c in r.s.ids:
        st = new.get(c) or (None if r.s.starting else r.s.cur.get(c))
        a = r.activity(st.act) if st is not None and st.act else None
        if a is not None and a.kind == "group" and st.target and CHAR_RE.match(st.target):
            busy.add(st.target)
    return [o for o in options if o not in busy]


def called(r: Planner, a, c: str) -> bool:
    """Whether ``c``, who has just settled into something, comes all the same when group activity
    ``a`` is called at its time (dinner is ready: the clock favours it now): not from bed, a
    private room or a short trip, nor one who follows someone."""
    st = r.s.cur.get(c)
    if st is None or st.absent or st.pose == "lying" or c in r.s.lead or c in r.s.lead.values():
        return False
    if clockmod.factor(r.clock, a.name, r.s.index, lambda: r.meals_of(c)) <= 1.0:
        return False
    o = r.world.objects.get(st.ref)
    now = r.activity(st.act)
    return not (o is not None and o.kind in r.kb.kinds("private")) and not (now is not None and (now.away or now.then))


def too_small(r: Planner, m, g, pool: list[str], want: int) -> bool:
    """Whether table ``g`` seats fewer of ``m``'s household than would come (the family eats at
    the dining table, not the two-seat table nearer by); False for a group of others."""
    if not m.party or any(r.members[o].party != m.party for o in pool):
        return False
    return len(r.world.seats_of(g.name)) < min(want, len(pool) + 1)


def leaders(new: dict[str, St]) -> set[str]:
    """Those whom others join in this keyframe (their "joins X" thoughts)."""
    return {m.group(1) for st in new.values() for m in [_JOINS.match(st.thought or "")] if m}


def settle(r: Planner, new: dict[str, St], led: Seats, fixed: set[str] = frozenset()) -> None:
    """Keep each party's group activity at one place and each "joins X" true (see the module
    docstring); ``fixed``: characters whose states stay as they are (the user's avatar)."""
    gather(r, new, led, fixed)
    verbs = group_verbs(r)
    seen: set[tuple[str, str]] = set()
    for c in sorted(new):
        st, m = new[c], r.members.get(c)
        if m is None or not m.party or st.absent or st.verb not in verbs or (m.party, st.verb) in seen:
            continue
        seen.add((m.party, st.verb))
        held = _held(r, m.party, st.verb, new, "")
        if len(held) < 2:
            continue
        room = {p: sum(led.free(x, "sitting", "?") for x in r.world.seats_of(p)) for p in held}
        main = max(held, key=lambda p: (len(held[p]), sum(x in fixed for x in held[p]), room[p], p))
        for p, who in sorted(held.items()):
            for w in who if p != main else ():
                if w not in fixed:
                    _move(r, w, main, held[main], new, led)
    _true_joins(r, new)
    if not fixed:  # (with a user's avatar, who keeps whom company is company.py's: its answers)
        _together(r, new, fixed)


def _together(r: Planner, new: dict[str, St], fixed: set[str]) -> None:
    """One of a party who sits down to something of its own (a book) where another of the party
    sits using what that seat faces (the tv from the sofa) does it with them (tv together)."""
    for c in sorted(new):
        st, m = new[c], r.members.get(c)
        before = r.s.cur.get(c)
        if m is None or not m.party or c in fixed or st.absent or st.pose != "sitting" or st.target is not None:
            continue
        if before is not None and before.key() == st.key():
            continue  # (only a new state: one already reading keeps reading)
        if before is not None and before.act and r.fetched_for.get(before.act) == st.act:
            continue  # (back with the book one fetched: one reads it)
        for o in r.cast.members:
            ot = new.get(o.id)
            if o.id == c or o.party != m.party or ot is None or ot.pose != "sitting" or ot.ref != st.ref:
                continue
            if not ot.target or CHAR_RE.match(ot.target) or ot.target not in r.world.served_by(st.ref):
                continue
            if r.world.unmet(ot.verb, st.ref, ot.target) is not None:
                continue
            if before is not None and before.key() == replace(st, verb=ot.verb, target=ot.target).key():
                continue  # (what it did before: a change is a change)
            new[c] = St(
                st.pose,
                st.ref,
                ot.verb,
                ot.target,
                f"sits down beside {o.id} to {ot.verb} together" + r.path(before.ref if before else None, st.ref),
                ot.act,
            )
            break


def _seat_ok(r: Planner, seat: str, c: str, new: dict[str, St], led: Seats) -> bool:
    """Whether ``c`` may sit on ``seat``: the ledger has room, and so do the states planned so far
    (one who carries on after all, reverted after the ledger was written, still sits there)."""
    if not led.free(seat, "sitting", c):
        return False
    o = r.world.objects.get(seat)
    cap = o.capacity("sitting") if hasattr(o, "capacity") else 1
    return sum(1 for y, st in new.items() if y != c and st.ref == seat and st.pose == "sitting") < cap


def _move(r: Planner, c: str, main: str, there: list[str], new: dict[str, St], led: Seats) -> None:
    """Send ``c`` to a free seat at ``main`` to do what ``there`` do, else to something else."""
    st = new.get(c) or r.s.cur[c]
    ref = next((x for x in there if x in new), there[0])
    model = new.get(ref) or r.s.cur[ref]
    seat = next((s for s in r.world.seats_of(main) if _seat_ok(r, s, c, new, led)), None)
    led.drop(st.ref, st.pose, c)
    if seat is None:  # (no room there: it waits where it was instead; at the start it stays)
        if c in r.s.cur:
            new[c] = r.fallback(r.members[c], led, new)
        else:
            led.put(st.ref, st.pose, c)
        return
    led.put(seat, "sitting", c)
    a = r.activity(model.act)
    what = r.say(a, main) if a is not None else f"{st.verb} at {main}"
    origin = (r.s.cur.get(c) or st).ref
    new[c] = St("sitting", seat, model.verb, model.target, f"joins {ref}: {what}" + r.path(origin, seat), model.act)


def _true_joins(r: Planner, new: dict[str, St]) -> None:
    """Each "joins X" names one doing the same at the same place now, else nobody."""
    for c, st in list(new.items()):
        m = _JOINS.match(st.thought or "")
        if not m:
            continue
        x, here = m.group(1), place_of(r, st)
        o = new.get(x)
        if o is not None and not o.absent and o.verb == st.verb and place_of(r, o) == here:
            continue
        mates = sorted(
            (y for y, s in new.items() if y != c and not s.absent and s.verb == st.verb and place_of(r, s) == here),
            key=lambda y: (bool(_JOINS.match(new[y].thought or "")), y),  # (one who does not join someone first)
        )
        rest = st.thought[m.end() :]
        new[c] = replace(st, thought=f"joins {mates[0]}: {rest}" if mates else rest)
