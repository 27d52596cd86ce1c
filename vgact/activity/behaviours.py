"""The built-in reasoner's behaviours: one function per kind of activity (activities.toml's
``kind``), each given the planner (vgact/activity/planner.py: its planning state ``r.s`` and
helpers) and a typed :class:`Step`: who plans, which activity, from where, the seat ledger, the
states planned so far in this keyframe. Each returns True when it planned ``step.member``'s
state (and any partner's) into ``step.new``, False when the activity does not fit here and now.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from . import coverage, groups, service
from .cast import Member
from .check import CHAR_RE
from .knowledge import KINDS, Activity
from .planner import Planner, party_free
from .seats import Seats
from .state import St, third


@dataclass
class Step:
    """One character's next state being planned."""

    member: Member
    activity: Activity
    origin: str | None
    """The object the character comes from (None at the start: anywhere)."""
    seats: Seats
    new: dict[str, St]
    """The states planned so far in this keyframe (the behaviour adds to them)."""
    t: int
    """The keyframe index."""
    start: bool = False
    """Planning the first keyframe (nobody walks from anywhere)."""
    partner: str | None = None
    """A fixed partner or client (the user's avatar someone answers)."""

    def parts(self) -> tuple:
        """The fields in order, for unpacking."""
        return (self.member, self.activity, self.origin, self.seats, self.new, self.t, self.start, self.partner)


def use(r: Planner, step: Step) -> bool:
    """Go to the nearest suitable free object of ``a.at`` (or one's own place) and use it."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    if a.where == "home":
        home = m.home
        if home is None:
            return False
        h = r.world.objects[home]
        if r.world.unmet(
            a.verb, home, next((x for x in r.world.served_by(home) if r.world.objects[x].kind in a.at), home)
        ):
            return False  # (a desk chair at a desk without a computer: no "use computer" there)
        if h.kind in a.at:
            pose, _, tk = r.pose_of(a, h.kind)
            if h.capacity(pose) == 0:
                pose = m.role.home_pose
            target = home if tk == "object" and pose == "standing" else None
        else:
            served = [x for x in r.world.served_by(home) if r.world.objects[x].kind in a.at]
            served.sort(key=lambda x: a.at.index(r.world.objects[x].kind))
            if not served:
                return False
            pose, _, tk = r.pose_of(a, r.world.objects[served[0]].kind)
            pose = "sitting"
            target = served[0] if tk == "object" else None
        if not led.free(home, pose, c):
            return False
        led.put(home, pose, c)
        new[c] = St(pose, home, a.verb, target, r.say(a, target or home) + r.path(origin, home), a.name)
        return True
    best = None
    for o in groups.meal_table(r, m, a, new, r.candidates(m, a)):
        if a.unoccupied and r.in_use(o.name, new):
            continue
        pose, from_seat, tk = r.pose_of(a, o.kind)
        if a.alone and r.used_with(o.name, a.verb, new, c):
            continue
        if from_seat:
            places = [
                s
                for s in r.world.seats_of(o.name)
                if r.world.objects[s].kind not in r.kb.kinds("use_only") and led.free(s, "sitting", c)
            ]
            pose = "sitting"
        else:
            places = [o.name] if o.capacity(pose) and led.free(o.name, pose, c) else []
        pref = a.at.index(o.kind) if o.kind in a.at else 0
        tgt = o.name if tk == "object" else None
        places = [p for p in places if r.world.unmet(a.verb, p, tgt or o.name) is None]
        for p in places:
            cost = r.cost(origin, p)
            if not math.isfinite(cost):
                continue
            cost += 1.5 * pref + 0.3 * r.s.rng.random() - coverage.bonus(r, o.name, a.name, new)
            if r.party_near(m, p, new):
                cost -= 4.0
            if origin == p:
                cost += 0.5  # a change of activity at the same spot is fine, but moving on is likelier
            if best is None or cost < best[0]:
                best = (cost, p, pose, o.name if tk == "object" else None)
    if best is None:
        return False
    _, place, pose, target = best
    led.put(place, pose, c)
    new[c] = St(pose, place, a.verb, target, r.say(a, target or place) + r.path(origin, place), a.name)
    return True


def stay(r: Planner, step: Step) -> bool:
    """Keep the place and the pose, do the verb there (a call, the menu, a word with the party)."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    st = new.get(c) if start else r.s.cur.get(c)
    if start:
        if not m.home:
            return False
        pose = m.role.home_pose
        if not led.free(m.home, pose, c):
            return False
        st = St(pose, m.home, "", None, "")
    if st is None or (a.pose and st.pose != a.pose):
        return False
    if a.verb == st.verb and a.target != "party":
        return False
    if r.world.objects[st.ref].kind in r.kb.kinds("private"):
        return False  # (nobody reads the menu or makes a call on the toilet: one goes back first)
    target = None
    if a.target == "party":
        mates = [o for o in r.cast.members if o.id != c and o.party and o.party == m.party and not o.user]
        anchor = r.world.anchor(st.ref)
        near = []
        for o in mates:
            ost = new.get(o.id) or r.s.cur.get(o.id)
            if ost is None or (o.id in new and not start and new[o.id].target not in (None, c)):
                continue
            leader = r.s.lead.get(o.id)
            if leader is not None and (not (leader in new and new[leader].target != o.id) or r.script_next(o)):
                continue  # (still answering someone; free once that one has moved on, unless served: one eats)
            if ost.ref == st.ref or r.world.anchor(ost.ref) == anchor:
                near.append(o.id)
        if not near:
            return False
        target = r.s.rng.choice(sorted(near))
        if st.target == target and st.verb == a.verb:
            return False
    led.put(st.ref, st.pose, c)
    new[c] = St(st.pose, st.ref, a.verb, target, r.say(a, st.ref, target), a.name)
    if target:
        r.answer(target, c, a.verb, new, led, start)
    return True


def _take_beside(r: Planner, c: str, pst: St | None, led) -> tuple[str, str] | None:
    """(place, pose) beside the one in state ``pst``, taken for ``c`` in the seat ledger; None
    where there is nobody or no room."""
    spot = r.beside(c, pst, led) if pst is not None else None
    if spot is not None:
        led.put(spot[0], spot[1], c)
    return spot


def talk(r: Planner, step: Step) -> bool:
    """Walk to a partner and talk; the partner answers."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    options = [partner] if partner else groups.not_leading(r, new, r.partners(m, a, origin, new, start))
    if not options:
        return False
    who = partner or r.pick(options)
    pst = new.get(who) or r.s.cur.get(who)
    spot = _take_beside(r, c, pst, led)
    if spot is None:
        return False
    place, pose = spot
    moved = r.path(origin, place)
    text = r.say(a, place, who) + moved if moved or start else f"turns to {who} to {a.verb}"
    new[c] = St(pose, place, a.verb, who, text, a.name)
    r.answer(who, c, a.verb, new, led, start)
    return True


def serve(r: Planner, step: Step) -> bool:
    """Walk to a seated (or lying) client and serve them; the client answers."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    roles = set(a.partner_roles())
    clients = []
    for o in r.cast.members:
        if partner is not None and o.id != partner:
            continue
        if o.id == c or (roles and o.role.key not in roles and not (o.user and partner == o.id)):
            continue
        if a.with_ == "celebrant" and o.id != r.cast.celebrant:
            continue
        st = new.get(o.id) if (start or o.user) else r.s.cur.get(o.id)
        if st is None or (o.id in new and not start and not o.user):
            continue
        if st.pose == "standing" and not (o.user and partner == o.id):
            continue  # (a user standing at the bar is served there)
        if o.id in r.s.lead or o.id in r.s.lead.values() or (o.id in r.s.had_service and not o.user):
            continue
        if not (r.user_answer_allowed(o.id, st, a.verb) if o.user else r.answer_allowed(o.id, a.verb)):
            continue  # (no order taken twice, no food before the order)
        if start and st.target and CHAR_RE.match(st.target):
            continue
        anchor = r.world.anchor(st.ref)
        if (
            a.client_at
            and r.world.objects[anchor].kind not in a.client_at
            and r.world.objects[st.ref].kind not in a.client_at
        ):
            continue  # (a table's guest, or one on a bench of the waiting room)
        if r.served_now(anchor, c, new, st.ref):
            continue
        recent = r.s.served.get(o.id, -99) >= t - 3
        cost = r.cost(origin, anchor)
        if math.isfinite(cost):
            clients.append((recent, cost, o.id, anchor))
    clients.sort()
    if not clients:
        return False
    fresh = [x for x in clients if not x[0]] or clients
    pick = service.called(r, c, [x[2] for x in clients]) or r.pick([x[2] for x in fresh])
    _, _, who, anchor = next(x for x in clients if x[2] == pick)
    if not led.free(anchor, "standing", c, soft=True):
        return False
    led.put(anchor, "standing", c)
    new[c] = St("standing", anchor, a.verb, who, r.say(a, anchor, who) + r.path(origin, anchor), a.name)
    for o in [who, *_table_party(r, who, anchor, a.verb, new, start)]:
        r.s.served[o] = t
        r.answer(o, c, a.verb, new, led, start)
    return True


def _table_party(r: Planner, who: str, anchor: str, verb: str, new: dict, start: bool) -> list[str]:
    """The others of ``who``'s party seated at the same ``anchor`` who may answer ``verb`` now: a
    waiter takes the whole table's order and brings the whole table's dishes."""
    party = r.members[who].party
    if not party:
        return []
    out = []
    for o in r.cast.members:
        if o.id == who or o.user or o.party != party or o.id in r.s.had_service:
            continue
        if o.id in new and not start:
            continue  # already doing something new this keyframe
        st = new.get(o.id) if start else r.s.cur.get(o.id)
        if st is None or st.absent or st.pose == "standing" or r.world.anchor(st.ref) != anchor:
            continue
        if start and st.target and CHAR_RE.match(st.target):
            continue  # (talking to someone else)
        if o.id in r.s.lead or o.id in r.s.lead.values() or not r.answer_allowed(o.id, verb):
            continue
        out.append(o.id)
    return out


def station(r: Planner, step: Step) -> bool:
    """Serve the client at one's station, calling the next waiting one over (a barber, a doctor)."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    roles = set(a.partner_roles())
    if partner is not None:  # the user sits down on a station: go there
        pst = new.get(partner) or r.s.cur.get(partner)
        if pst is None or r.world.objects[pst.ref].kind not in a.at or not led.free(pst.ref, "standing", c):
            return False
        led.put(pst.ref, "standing", c)
        new[c] = St("standing", pst.ref, a.verb, partner, r.say(a, pst.ref, partner) + r.path(origin, pst.ref), a.name)
        return True
    station = m.home
    if station is None or r.world.objects[station].kind not in a.at or not led.free(station, "standing", c):
        return False
    waiting = []
    for o in r.cast.members:
        if o.user or o.id == c or (roles and o.role.key not in roles) or o.id in r.s.had_service:
            continue
        if o.id in r.s.lead or o.id in r.s.lead.values():
            continue
        if not start and o.id in new:
            continue
        st = new.get(o.id) if start else r.s.cur.get(o.id)
        if st is None or (start and st.target and CHAR_RE.match(st.target)):
            continue
        if r.world.objects[st.ref].kind in a.at:
            continue  # already in a chair
        if not r.answer_allowed(o.id, a.verb):
            continue  # (examined once, after checking in)
        cost = r.cost(station, st.ref)
        if math.isfinite(cost):  # (first come, first served: activity/service.py)
            waiting.append((o.id != service.called(r, c, [o.id]), service.since(r, o.id), cost, o.id))
    waiting.sort()
    if not waiting or not (_let_go(r, step, station) and led.free(station, "sitting", waiting[0][-1])):
        return False
    who = waiting[0][-1]
    before = new.get(who) if start else r.s.cur.get(who)
    led.drop(before.ref, before.pose, who)
    led.put(station, "sitting", who)
    led.put(station, "standing", c)
    new[c] = St("standing", station, a.verb, who, r.say(a, station, who) + r.path(origin, station), a.name)
    soc = r.kb.answer_of(a.verb)
    verb = soc.answer if soc and soc.answer else r.kb.engine.sit
    says = soc.says.format(partner=c) if soc and soc.says else f"sits down at {station}"
    new[who] = St(
        "sitting",
        station,
        verb,
        c,
        f"is called to {station}; {says}" + ("" if start else r.path(before.ref, station)),
        None,
    )
    r.s.had_service.add(who)
    return True


def _let_go(r: Planner, step: Step, station: str) -> bool:
    """The client just served at ``station`` gets up now for what follows its service (the
    mirror after a haircut), so that the next one may sit down; True when the chair is left (or
    nobody was in it), False when that client has nowhere to go."""
    c, a, led, new, t = step.member.id, step.activity, step.seats, step.new, step.t
    last = None if step.start else r.s.cur[c].target
    if not last or r.s.lead.get(last) != c or last in new or r.s.cur[last].ref != station:
        return True
    then = r.activity(a.client_then)
    led.drop(station, r.s.cur[last].pose, last)
    if then is not None and realize(r, r.members[last], then, station, led, new, t):
        return True
    led.put(station, r.s.cur[last].pose, last)
    return False


def group(r: Planner, step: Step) -> bool:
    """Gather people at one object of ``a.at`` (a family at the table, a class at the board, a
    meeting around its table); a ``lead_verb`` leader stands at ``lead_at`` and the others turn to
    the leader. Those already sitting at it keep their seats."""
    m, a, origin, led, new, t, start, partner = step.parts()
    lo, hi = a.size
    want = hi if a.with_ == "party" else r.s.rng.randint(lo, hi)  # a party does it together, all who can
    pool = groups.willing(r, a, r.partners(m, a, origin, new, start))
    if not start:  # someone who just settled into something (asleep, mid-shower) is not pulled along
        pool = [o for o in pool if r.hazard(o) > 0 or r.s.cur[o].act is None or groups.called(r, a, o)]
    if len(pool) + 1 < lo:
        return False
    cands = groups.where_held(r, m, a, new, r.candidates(m, a))
    for g in sorted(cands, key=lambda o: (groups.too_small(r, m, o, pool, want), r.cost(origin, o.name))):
        if not math.isfinite(r.cost(origin, g.name)) or (a.unoccupied and r.in_use(g.name, new)):
            continue
        if r.world.unmet(a.verb, g.name) or (a.lead_verb and r.world.unmet(a.lead_verb, g.name)):
            continue
        plan = _group_plan(r, step, g, pool, want)
        if plan is not None:
            _group_place(r, step, g, *plan)
            return True
    return False


def _group_plan(r: Planner, step: Step, g, pool: list[str], want: int):
    """(pose, target kind, lead object, members, their seats) for a group at ``g``, or None."""
    m, a, led, new, start = step.member, step.activity, step.seats, step.new, step.start
    lo = a.size[0]
    pose, from_seat, tk = r.pose_of(a, g.kind)
    lead_obj = None
    if a.lead_verb:
        leads = [
            o
            for o in r.world.of_kind(*a.lead_at)
            if r.world.same_zone(g.name, o.name) and led.free(o.name, "standing", m.id, soft=True)
        ]
        if not leads:
            return None
        lead_obj = min(leads, key=lambda o: r.world.walk(g.name, o.name)).name
    before = {who: (new.get(who) if start else r.s.cur.get(who)) for who in pool}
    if from_seat:
        pose = "sitting"
        slots = [s for s in r.world.seats_of(g.name) if r.world.objects[s].kind not in r.kb.kinds("private")]
        keepers = [w for w in pool if before[w] is not None and before[w].pose == "sitting" and before[w].ref in slots]
        free = [s for s in slots if led.free(s, "sitting", "?")]
    else:
        keepers = []
        free = [g.name] * max(g.capacity(pose) - len(led.at.get((g.name, pose), set())), 0)
    leader_seat = 0 if lead_obj else 1
    room = len(free) + len(keepers) - leader_seat
    n = min(want - 1, len(pool), room)
    if n + 1 < lo or (not lead_obj and not free):
        return None
    others = [w for w in pool if w not in keepers]
    others = sorted(others[: max(2 * n, n)], key=lambda x: r.s.rng.random())
    members = (keepers + others)[:n]
    seats: dict[str, str] = {}
    spare = list(free[leader_seat:]) if not lead_obj else list(free)
    for w in members:
        if w in keepers:
            seats[w] = before[w].ref
        elif spare:
            seats[w] = spare.pop(0)
    members = [w for w in members if w in seats]
    if len(members) + 1 < lo:
        return None
    return pose, tk, lead_obj, members, seats, (free[0] if not lead_obj else None), before


def _group_place(r: Planner, step: Step, g, pose, tk, lead_obj, members, seats, own, before) -> None:
    """Write the group's states (leader, then members) into ``step.new``."""
    m, a, origin, led, new, start = step.member, step.activity, step.origin, step.seats, step.new, step.start
    c = m.id
    if lead_obj:
        led.put(lead_obj, "standing", c)
        new[c] = St("standing", lead_obj, a.lead_verb, lead_obj, r.say(a, g.name) + r.path(origin, lead_obj), a.name)
    else:
        led.put(own, pose, c)
        new[c] = St(
            pose, own, a.verb, g.name if tk == "object" else None, r.say(a, g.name) + r.path(origin, own), a.name
        )
    for who in members:
        seat, b = seats[who], before[who]
        led.drop(b.ref, b.pose, who)
        led.put(seat, pose, who)
        tgt = c if lead_obj else (g.name if tk == "object" else None)
        if lead_obj and a.name == "meeting":
            text = f"joins the meeting {c} leads at {g.name}"
        elif lead_obj:
            text = f"{third(a.verb)} to {c} at {g.name}"
        else:
            text = f"joins {c}: " + r.say(a, g.name)
        new[who] = St(pose, seat, a.verb, tgt, text + ("" if start else r.path(b.ref, seat)), a.name)


def join(r: Planner, step: Step) -> bool:
    """Come to ``step.partner`` and be with them: on a free seat beside them doing what they do
    with the same object (the tv they watch), else beside them talking to them."""
    m, a, origin, led, new, t, start, partner = step.parts()
    c = m.id
    pst = new.get(partner) if partner else None
    spot = _take_beside(r, c, pst, led)
    if spot is None:
        return False
    place, pose = spot
    share = (
        pose == pst.pose == "sitting"
        and pst.target is not None
        and pst.target in r.world.objects
        and pst.target != pst.ref
        and r.world.unmet(pst.verb, place, pst.target) is None
    )
    moved = r.path(origin, place)
    if share:
        new[c] = St(
            pose,
            place,
            pst.verb,
            pst.target,
            f"sits down beside {partner} on {place} to {pst.verb} together" + moved,
            a.name,
        )
    else:
        how = "sits down beside" if pose == "sitting" else "comes over to"
        new[c] = St(pose, place, r.kb.engine.talk, partner, f"{how} {partner} at {place} for a talk" + moved, a.name)
    return True


BEHAVIOURS: dict[str, Callable[[Planner, Step], bool]] = {kind: globals()[kind] for kind in KINDS}
"""activities.toml ``kind`` -> its behaviour, the function of that name: the kinds are knowledge.KINDS
(the one table of them, which the knowledge base's loader checks activities against)."""


def realize(
    r: Planner,
    m: Member,
    a: Activity | None,
    origin: str | None,
    led: Seats,
    new: dict[str, St],
    t: int,
    start: bool = False,
    partner: str | None = None,
) -> bool:
    """Plan ``m`` doing ``a`` (from ``origin``) into ``new`` by the behaviour of its kind, where its
    script and its party allow it now; True when it did."""
    if a is None:
        return False
    if not r.allowed(m.id, a.verb) or not party_free(r, m, a.verb, new):
        return False  # its script says not now (no meal before it is served, no second order)
    if m.party and (a.away or a.then) and a.kind == "use" and mate_away(r, m, a, new):
        return False  # (one of a party at a time slips out to the toilet)
    if partner is None and fetch_first(r, m, a, origin, led, new, t, start):
        return True
    return BEHAVIOURS[a.kind](r, Step(m, a, origin, led, new, t, start, partner))


def fetch_first(
    r: Planner, m: Member, a: Activity, origin, led: Seats, new: dict[str, St], t: int, start: bool
) -> bool:
    """Plan ``a``'s fetching trip (activities.toml ``fetch``: a book from the shelf before reading)
    for ``m`` instead of ``a``, where the scene has what the trip uses and ``m`` is not just back
    from it (then ``a`` itself follows); True when it did."""
    f = r.activity(a.fetch) if a.fetch else None
    if f is None or not any(o.kind in f.at for o in r.world.objects.values()):
        return False
    now = None if r.s.starting else r.s.cur.get(m.id)
    return (now is None or now.act != f.name) and realize(r, m, f, origin, led, new, t, start)


def mate_away(r: Planner, m: Member, a: Activity, new: dict[str, St]) -> bool:
    """Whether someone of ``m``'s party is on the short trip ``a`` (or its follow-up) now."""
    trip = {a.name, a.then} - {""}
    for o in r.cast.members:
        if o.id != m.id and o.party == m.party:
            st = new.get(o.id) or r.s.cur.get(o.id)
            if st is not None and st.act in trip:
                return True
    return False
