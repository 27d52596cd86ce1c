"""Service waits, for the story section of `vgact evaluate`: how long each visiting party waits
for the staff at each step of its script that staff do for it, and the waits that are slow.

A *service step* is a step of a client's script (scripts.toml) whose verbs hold the answer to a
social verb that ``serves`` (social.toml: "order" answers "take order", "thank" answers "serve
food", "get examined" answers "examine"). A *visiting party* is a party (or a lone character
without one) of a role with ``visits`` (roles.toml). For each party and service step:

* it **waits** in a keyframe where one of its members is in the scene, not standing and where
  staff of the scene are able to serve it (seated at its table, on the bench of the waiting room;
  not on the toilet), has done every step the service comes after in an earlier keyframe (for
  the first state: what that state implies), and nobody of the party has begun the step yet;
* ``wait`` is the number of such keyframes before one of the party begins the step (``served``:
  that keyframe; None when the activity ends first);
* the wait is **slow** when it is longer than ``SLOW_AFTER`` keyframes and, in one of its
  keyframes, a member of the staff able to do the step was idle: in the scene, its state aimed
  at no client (standing by, clearing a table, nothing aimed at a party). A staff member is able
  when its role's repertoire (roles.toml) has a serve or station activity (activities.toml) whose
  verb the step answers, for the client's role (``with``) and, for serve, at what the client sits
  at (``client_at``).
"""

from __future__ import annotations

import re

SLOW_AFTER = 2  # keyframes a party may wait for a step however free the staff are
STAFFED = ("serve", "station")  # the activity kinds by which staff serve a client (activities.toml)
CHAR = re.compile(r"^character_[0-9]+$")


def service_steps(kb, script) -> dict[str, set[str]]:
    """Step name -> the serving verbs it answers, for ``script``'s service steps."""
    out: dict[str, set[str]] = {}
    for verb, soc in kb.social.items():
        if not soc.serves or not soc.answer:
            continue
        st = script.step_of(soc.answer)
        if st is not None and soc.answer != verb:
            out.setdefault(st.name, set()).add(verb)
    return out


def _able(kb, staff_role, client_role, verbs: set[str], kinds: set[str]) -> bool:
    """Whether a character of ``staff_role`` can serve ``verbs`` to a ``client_role`` sitting at
    ``kinds`` (its seat and what the seat serves)."""
    for name in staff_role.activities:
        a = kb.activities.get(name)
        if a is None or a.kind not in STAFFED or a.verb not in verbs:
            continue
        roles = a.partner_roles()
        if roles and client_role.key not in roles:
            continue
        if a.kind == "serve" and a.client_at and not kinds & set(a.client_at):
            continue
        return True
    return False


def _parties(activity: dict, role) -> dict[str, list[str]]:
    """Party (or lone visitor) -> its visiting members."""
    out: dict[str, list[str]] = {}
    for c in activity["characters"]:
        if c.get("user") or role(c["id"]).visits is None:
            continue
        out.setdefault(c.get("party") or c["id"], []).append(c["id"])
    return out


def _done_before(kb, activity: dict, script_of, members: list[str]) -> list[set[str]]:
    """For each keyframe, the script steps the party has done in an earlier keyframe (a first
    state implies what its step comes after; a step begun counts from the keyframe after)."""
    out, done, seen, prev = [], set(), set(), {}
    for kf in activity["keyframes"]:
        out.append(set(done))
        for s in kf["states"]:
            c = s["character"]
            if c not in members or s.get("pose") == "absent":
                continue
            it = s.get("interaction") or {}
            key = (s.get("reference"), it.get("verb"), it.get("target"))
            sc = script_of(c)
            step = sc.step_of(it.get("verb") or "") if sc else None
            if step is not None and prev.get(c) != key:
                done |= sc.implied(step) if c not in seen else {step.name}
            prev[c] = key
            seen.add(c)
    return out


def _idle(st: dict | None, clients: set[str]) -> bool:
    """Whether a staff member in state ``st`` is idle: in the scene, aimed at no client."""
    if st is None or st.get("pose") == "absent":
        return False
    return (st.get("interaction") or {}).get("target") not in clients


def _wait(
    activity: dict, members: list[str], step, before: list[set[str]], staff: list[str], clients, able
) -> dict | None:
    """One party's wait at ``step`` (see :func:`service_waits`), or None where it never waits."""
    ready = served = None
    wait, idle = 0, []
    for k, kf in enumerate(activity["keyframes"]):
        done = before[k]
        if step.name in done:
            break
        by = {s["character"]: s for s in kf["states"]}
        mine = [by[c] for c in members if c in by and by[c].get("pose") != "absent"]
        waiting = [
            s
            for s in mine
            if s.get("pose") != "standing" and all(a in done for a in step.after) and any(able(c, s) for c in staff)
        ]
        if waiting and ready is None:
            ready = kf["index"]
        if any((s.get("interaction") or {}).get("verb") in step.verbs for s in mine):
            served = kf["index"] if ready is not None else None
            break
        if not waiting:
            continue
        wait += 1
        for c in staff:
            if _idle(by.get(c), clients) and any(able(c, s) for s in waiting):
                idle.append({"keyframe": kf["index"], "staff": c, "verb": (by[c].get("interaction") or {}).get("verb")})
    if ready is None:
        return None
    return {
        "ready": ready,
        "served": served,
        "wait": wait,
        "idle_staff": idle[:20],
        "slow": wait > SLOW_AFTER and bool(idle),
    }


def service_waits(kb, activity: dict, role, kinds_of) -> list[dict]:
    """Every visiting party's wait at each of its service steps (see the module docstring):
    {party, members, step, ready (its first waiting keyframe), served (None: not by the end),
    wait, idle_staff (staff able and idle in a waiting keyframe, with the keyframe), slow}.
    ``role(cid)``: a character's resolved role; ``kinds_of(ref)``: the categories of a seat and
    of what it serves."""
    chars = {c["id"]: c for c in activity["characters"]}
    staff = [c for c in chars if not chars[c].get("user") and role(c).visits is None and not role(c).client]
    clients = {c for c in chars if role(c).visits is not None or role(c).client}

    def script_of(c):
        r = role(c)
        return kb.script_for(r.scene_type, r.key)

    out = []
    for party, members in sorted(_parties(activity, role).items()):
        sc = script_of(members[0])
        if sc is None:
            continue
        before = _done_before(kb, activity, script_of, members)
        served_by = service_steps(kb, sc)
        for step in (st for st in sc.steps if st.name in served_by):
            verbs = served_by[step.name]

            def able(s, st, verbs=verbs):
                return _able(kb, role(s), role(st["character"]), verbs, kinds_of(st.get("reference")))

            w = _wait(activity, members, step, before, staff, clients, able)
            if w is not None:
                out.append({"party": party, "members": sorted(members), "step": step.name, **w})
    return out
