"""Service in turn: the built-in reasoner's staff serve waiting clients first come, first served.

A client *waits* for one of a staff member's serve or station activities (activities.toml) when
that activity's answer (social.toml) is the next step of the client's script it may begin (its
order once the menu is read, its dishes once it has ordered, its haircut on coming in), where
the activity serves it (``with``, ``client_at``). Each keyframe, before anyone changes:

* the waiting clients queue by the keyframe they have waited since (:func:`since`: where the
  last step of their script began, or where they came in), a table's party as one;
* in that order, each is given the nearest staff member free to change who can serve it, and who
  is not in the middle of serving someone else (a barber halfway through a haircut): a free
  waiter goes to the longest-waiting party before standing by or clearing a table;
* the called staff change first (the reasoner's step 1) and try the service that fits their
  client first (:func:`tries`); the serve and station behaviours pick that client
  (:func:`called`);
* staff who change of their own accord (done with a haircut) change before the clients do
  (:func:`staff_first`) and go to the longest-waiting client nobody is called to yet
  (:func:`on_change`).

`vgact evaluate`'s story section measures the waits this keeps short (evaluation/service.py).
"""

from __future__ import annotations

from .cast import Member
from .check import CHAR_RE
from .kbtypes import KINDS, SERVE
from .planner import Planner

STATION = KINDS[4]  # the activity kind of staff who serve a client at their own station (a barber)


def services(r: Planner, m: Member) -> list[str]:
    """``m``'s serve and station activities, the likeliest first."""
    rep = r.repertoire(m)
    return sorted((n for n in rep if r.activity(n).kind in (SERVE, STATION)), key=lambda n: (-rep[n], n))


def waiting(r: Planner, o: Member, a, t: int) -> bool:
    """Whether client ``o`` sits waiting for service activity ``a``: its answer is the next step of
    the client's script (to order once the menu is read, to be brought the dishes once ordered)."""
    st = r.s.cur.get(o.id)
    if st is None or st.absent or st.pose == "standing" or o.id in r.s.lead or o.id in r.s.had_service:
        return False
    soc, p = r.kb.answer_of(a.verb), r.s.progress.get(o.id)
    if soc is None or not soc.answer or p is None or p.script is None:
        return False  # (unscripted guests, at a bar, are served as the staff see fit)
    step = p.script.step_of(soc.answer)
    if step is None or step.name in p.done or r.s.served.get(o.id, -99) >= t - 1 or not r.answer_allowed(o.id, a.verb):
        return False
    roles = set(a.partner_roles())
    if roles and o.role.key not in roles:
        return False
    if a.kind == STATION:
        return r.world.objects[st.ref].kind not in a.at  # (not in a chair of the station already)
    kinds = {r.world.objects[r.world.anchor(st.ref)].kind, r.world.objects[st.ref].kind}
    return not a.client_at or bool(kinds & set(a.client_at))


def since(r: Planner, c: str) -> int:
    """The keyframe from which client ``c`` has waited: where the last step of its script began,
    or where it came in (the later)."""
    p = r.s.progress.get(c)
    came = last = 0
    prev = None
    for kf in r.s.history:
        s = next((x for x in kf["states"] if x["character"] == c), None)
        if s is None or s["pose"] == "absent":
            prev = None
            continue
        it = s.get("interaction") or {}
        key = (s.get("reference"), it.get("verb"), it.get("target"))
        if prev is None:
            came = kf["index"]
        elif key != prev and p is not None and p.script is not None and p.script.step_of(it.get("verb") or ""):
            last = kf["index"]
        prev = key
    return max(came, last)


def _busy(r: Planner, c: str) -> bool:
    """Whether staff member ``c`` is in the middle of serving someone (not to be called away)."""
    st = r.s.cur[c]
    return bool(st.target and CHAR_RE.match(st.target)) and r.hazard(c) < 1.0


def _queue(r: Planner, t: int, staff: list[str], acts: dict) -> list[list[str]]:
    """The clients waiting for one of ``staff`` (``acts``: each one's service activities), a
    table's party as one, the longest-waiting first."""
    queue: dict[tuple, list[str]] = {}
    for o in r.cast.members:
        if o.role.client and not o.user and any(waiting(r, o, a, t) for c in staff for a in acts[c]):
            queue.setdefault((o.party or o.id, r.world.anchor(r.s.cur[o.id].ref)), []).append(o.id)
    return sorted(queue.values(), key=lambda ids: (min(since(r, x) for x in ids), sorted(ids)))


def _assign(r: Planner, t: int, staff: list[str], acts: dict, ids: list[str]) -> None:
    """Call the nearest of ``staff`` not called yet who can serve the waiting ``ids`` to them."""
    able = [
        (r.cost(r.s.cur[c].ref, r.s.cur[x].ref), c, x)
        for c in staff
        if c not in r.s.called_to
        for x in ids
        if any(waiting(r, r.members[x], a, t) for a in acts[c])
    ]
    if able:
        _, c, x = min(able)
        r.s.called_to[c] = x


def calls(r: Planner, t: int, free: list[str]) -> list[str]:
    """The staff called to waiting clients in this keyframe (see the module docstring), the one
    called to the longest-waiting client first; notes each one's client in ``r.s.called_to``."""
    staff = [c for c in free if not r.members[c].role.client and not _busy(r, c)]
    acts = {c: [r.activity(n) for n in services(r, r.members[c])] for c in staff}
    staff = [c for c in staff if acts[c]]
    r.s.called_to = {}
    for ids in _queue(r, t, staff, acts) if staff else []:
        _assign(r, t, staff, acts, ids)
    return list(r.s.called_to)


def on_change(r: Planner, m: Member, t: int) -> list[str]:
    """What staff member ``m``, changing now, tries first: the services for the client it is
    called to, else (done with a client, say) for the longest-waiting client nobody is called to
    yet; nothing where no client waits for it."""
    if m.id not in r.s.called_to and not m.role.client and not m.user:
        acts = {m.id: [r.activity(n) for n in services(r, m)]}
        if acts[m.id]:
            taken = set(r.s.called_to.values())
            for ids in _queue(r, t, [m.id], acts):
                if not taken & set(ids):
                    _assign(r, t, [m.id], acts, ids)
                    break
    return tries(r, m, t) if m.id in r.s.called_to else []


def staff_first(r: Planner, wants: list[str], t: int) -> list[str]:
    """``wants`` (who changes now, in order) with the staff for whom a client waits first: one
    done with a haircut calls the next customer before that one turns to a magazine."""
    staff = []
    for c in wants:
        m = r.members[c]
        acts = {c: [r.activity(n) for n in services(r, m)]} if not m.role.client and not m.user else {}
        if acts and acts[c] and _queue(r, t, [c], acts):
            staff.append(c)
    return staff + [c for c in wants if c not in staff]


def tries(r: Planner, m: Member, t: int) -> list[str]:
    """A called staff member's service activities, those that serve its client first."""
    names = services(r, m)
    who = r.s.called_to.get(m.id)
    if who is None:
        return names
    fits = [n for n in names if waiting(r, r.members[who], r.activity(n), t)]
    return fits + [n for n in names if n not in fits]


def called(r: Planner, c: str, options: list[str]) -> str | None:
    """The client staff member ``c`` was called to, where it is one of ``options``; else None."""
    who = None if r.s.starting else r.s.called_to.get(c)
    return who if who in options else None
