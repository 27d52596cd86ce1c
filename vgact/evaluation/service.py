"""Service waits, for the story section of `vgact evaluate`: how long each visiting party waits
for the staff at each step of its script that staff do for it, and the waits that are slow.

A *service step* is a step of a client's script (scripts.toml) whose verbs hold the answer to a
social verb that ``serves`` (social.toml: "order" answers "take order", "thank" answers "serve
food", "get examined" answers "examine"). A *visiting party* is a party (or a lone character
without one) of a role with ``visits`` (roles.toml). For each member of a party and service step:

* it **waits** in a keyframe where it is in the scene, not standing and where staff of the scene
  are able to serve it (seated at its table, on the bench of the waiting room; not on the
  toilet), has done every step the service comes after in an earlier keyframe (for the first
  state: what that state implies; a party step, one pays for the table, counts for all), and
  has not begun the step yet;
* ``wait`` is the number of such keyframes before it begins the step (``served``: that keyframe;
  None when the activity ends first); a party waits as long as the member that waits longest;
* the wait is **slow** when it is longer than ``SLOW_AFTER`` keyframes and, in one of its
  keyframes, a member of the staff able to do the step was idle: in the scene, its state aimed
  at no client (standing by, clearing a table, nothing aimed at a party). A staff member is able
  when its role's repertoire (roles.toml) has a serve or station activity (activities.toml) whose
  verb the step answers, for the client's role (``with``) and, for serve, at what the client sits
  at (``client_at``).
"""

from __future__ import annotations

from ..activity.kbtypes import KINDS, SERVE

SLOW_AFTER = 2  # keyframes a party may wait for a step however free the staff are
STAFFED = (SERVE, KINDS[4])  # the activity kinds by which staff serve a client (activities.toml)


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
        if a.kind == SERVE and a.client_at and not kinds & set(a.client_at):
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


def _done_before(activity: dict, script_of, members: list[str]) -> dict[str, list[set[str]]]:
    """Member -> for each keyframe, the script steps it has done in an earlier keyframe (a first
    state implies what its step comes after; a party step one of the party did counts for all)."""
    out: dict[str, list[set[str]]] = {c: [] for c in members}
    done: dict[str, set[str]] = {c: set() for c in members}
    shared: set[str] = set()
    prev: dict[str, tuple] = {}
    for kf in activity["keyframes"]:
        for c in members:
            out[c].append(done[c] | shared)
        for s in kf["states"]:
            c = s["character"]
            if c not in done or s.get("pose") == "absent":
                continue
            it = s.get("interaction") or {}
            key = (s.get("reference"), it.get("verb"), it.get("target"))
            sc = script_of(c)
            step = sc.step_of(it.get("verb") or "") if sc else None
            if step is not None and prev.get(c) != key:
                done[c] |= sc.implied(step) if c not in prev else {step.name}
                shared |= {step.name} if step.party else set()
            prev[c] = key
    return out


def _idle(st: dict | None, clients: set[str]) -> bool:
    """Whether a staff member in state ``st`` is idle: in the scene, aimed at no client."""
    if st is None or st.get("pose") == "absent":
        return False
    return (st.get("interaction") or {}).get("target") not in clients


def _wait(activity: dict, c: str, step, before: list[set[str]], staff: list[str], clients, able) -> dict | None:
    """Member ``c``'s wait at ``step`` (see :func:`service_waits`), or None where it never waits."""
    ready = served = None
    wait, idle = 0, []
    for k, kf in enumerate(activity["keyframes"]):
        done = before[k]
        if step.name in done:
            break
        by = {s["character"]: s for s in kf["states"]}
        s = by.get(c)
        if s is None or s.get("pose") == "absent":
            continue
        waits = s.get("pose") != "standing" and all(a in done for a in step.after) and any(able(x, s) for x in staff)
        if waits and ready is None:
            ready = kf["index"]
        if (s.get("interaction") or {}).get("verb") in step.verbs:
            served = kf["index"] if ready is not None else None
            break
        if not waits:
            continue
        wait += 1
        for x in staff:
            if _idle(by.get(x), clients) and able(x, s):
                idle.append({"keyframe": kf["index"], "staff": x, "verb": (by[x].get("interaction") or {}).get("verb")})
    if ready is None:
        return None
    return {
        "member": c,
        "ready": ready,
        "served": served,
        "wait": wait,
        "idle_staff": idle[:20],
        "slow": wait > SLOW_AFTER and bool(idle),
    }


def service_waits(kb, activity: dict, role, kinds_of) -> list[dict]:
    """Every visiting party's wait at each of its service steps (see the module docstring):
    {party, members, step, and of the member that waits longest: member, ready (its first
    waiting keyframe), served (None: not by the end), wait, idle_staff (staff able and idle in a
    waiting keyframe, with the keyframe), slow}.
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
        before = _done_before(activity, script_of, members)
        served_by = service_steps(kb, sc)
        for step in (st for st in sc.steps if st.name in served_by):
            verbs = served_by[step.name]

            def able(s, st, verbs=verbs):
                return _able(kb, role(s), role(st["character"]), verbs, kinds_of(st.get("reference")))

            each = [w for c in members if (w := _wait(activity, c, step, before[c], staff, clients, able))]
            if each:  # (the party waits as long as the member that waits longest)
                w = max(each, key=lambda w: (w["slow"], w["wait"]))
                out.append({"party": party, "members": sorted(members), "step": step.name, **w})
    return out
