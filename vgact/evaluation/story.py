"""The story section of `vgact evaluate`: does the activity read as a story?

* ``precondition_violations``: script steps (scripts.toml) begun before a step they come after
  (a meal before it was served, an exam before checking in); a character's first state may be
  in the middle of its script (what it comes after counts as done);
* ``repeated_steps``: once-only steps begun a second time (a second order);
* ``interplay``: states that involve another character / all states (its target is one, another
  character's target is it, or its party does the same at the same table or seat);
* ``reasoned_changes``: state changes whose thought names something of the keyframe before (the
  object or person the character was with, someone who turned to it) or that answer someone /
  all state changes;
* ``keeps_share``: thoughts that begin with "keeps" / states after the first keyframe;
* ``arrivals``, ``departures``: characters coming into the scene (absent, then present) and
  leaving it (present, then absent); ``through_entrance``: those of them that walk through an
  entrance / all of them: in animation.json, where animate has run, the walk into the new state
  begins (or the walk out ends) within ``ENTRANCE_TOL`` of the entrance's point; before that,
  the absent state names an entrance of activity.json's ``entrances``.
* ``service_waits``, ``max_service_wait``, ``slow_service``: how many keyframes each visiting
  party waits for each step staff do for it (its order taken, its food brought), and the waits
  longer than two keyframes while staff able to do the step stood idle (evaluation/service.py).
A user avatar's states are not counted (absent states neither: nobody is there).
"""

from __future__ import annotations

import re

import numpy as np

from . import service
from .activity import _world
from .context import Run, share

ENTRANCE_TOL = 0.35  # metres: a walk in starts (a walk out ends) this near the entrance's point
JOIN_REACH = 3.5  # metres from what a joiner uses within which its partner is "there" (a meeting's leader at the tv)
SLEEP = frozenset({"sleep", "nap", "take a nap"})
AWAKE = (9 * 60, 20 * 60)  # minutes of the day: sleeping from 9:00 to 20:00 is against the clock, unless a nap
JOINS = re.compile(r"^joins (?:the [a-z ]+?)?(character_[0-9]+)\b")
CHAR = re.compile(r"^character_[0-9]+$")


def _moves_into(timeline: list[dict], k: int) -> list[dict]:
    return [e for e in timeline if e["kind"] == "move" and e["keyframe"] == k]


def through_entrance(activity: dict, anim: dict | None, visits: list[dict]) -> list[dict]:
    """The comings and goings that do not pass an entrance (see the module docstring), with why."""
    points = {e["id"]: np.asarray(e["point"], float) for e in activity.get("entrances") or []}
    tls = {c["character"]: c["timeline"] for c in (anim or {}).get("characters", [])}
    bad = []
    for v in visits:
        p = points.get(v["entrance"])
        if p is None:
            bad.append({**v, "problem": f"entrance {v['entrance']!r} is not in activity.json's entrances"})
            continue
        if anim is None or v["character"] not in tls:
            continue
        walks = [
            e for e in _moves_into(tls[v["character"]], v["keyframe"]) if e.get("move") == "walk" and e.get("waypoints")
        ]
        if not walks:
            bad.append({**v, "problem": "no walk in animation.json"})
            continue
        end = walks[0]["waypoints"][0] if v["kind"] == "arrival" else walks[-1]["waypoints"][-1]
        gap = float(np.linalg.norm(np.asarray(end, float) - p))
        if gap > ENTRANCE_TOL:
            bad.append(
                {
                    **v,
                    "problem": f"the walk {'starts' if v['kind'] == 'arrival' else 'ends'} {gap:.2f} m "
                    f"from {v['entrance']}",
                }
            )
    return bad


def score(run: Run, cfg) -> dict:
    """The story section (see the module docstring)."""
    from ..activity import cast as castmod
    from ..activity import knowledge, story

    activity = run.get("activity.json")
    world = _world(run)
    kb = knowledge.load(run.stage_settings("activity").get("knowledge") or None, run.packs("activity"))
    stype = kb.scene_types.get(activity.get("scene_type") or "generic", kb.scene_types["generic"])
    chars = {c["id"]: c for c in activity["characters"]}

    roles: dict[str, object] = {}

    def role(cid: str):  # asked for every state: each character's role resolved once
        if cid not in roles:
            c = chars[cid]
            venue = kb.scene_types.get(c.get("venue") or "", stype)
            roles[cid] = castmod.resolve_role(kb, venue, c["role"])
        return roles[cid]

    r = story.story(
        kb,
        activity,
        lambda c: role(c).scene_type,
        lambda c: role(c).key,
        lambda ref: world.anchor(ref) if ref in world.objects else ref,
    )
    hits, n = r["interplay"]
    why, changes = r["reasoned"]
    keeps, later = r["keeps"]
    visits = [v for v in r["visits"] if not chars[v["character"]].get("user")]
    missed = through_entrance(activity, run.maybe("animation.json"), visits)
    checks = coherence(run, kb, activity, role, lambda ref: world.anchor(ref) if ref in world.objects else ref)
    waits = service.service_waits(kb, activity, role, lambda ref: _kinds(world, ref))
    checks["slow_service"] = [w for w in waits if w["slow"]]
    return {
        "status": "scored",
        "precondition_violations": len(r["violations"]),
        "repeated_steps": len(r["repeats"]),
        "interplay": share(hits, n),
        "reasoned_changes": share(why, changes),
        "keeps_share": share(keeps, later),
        "arrivals": sum(v["kind"] == "arrival" for v in visits),
        "departures": sum(v["kind"] == "departure" for v in visits),
        "through_entrance": share(len(visits) - len(missed), len(visits)),
        **{k: (len(v) if v is not None else "not applicable") for k, v in checks.items()},
        "service_waits": [{k: w[k] for k in ("party", "step", "wait")} for w in waits][:100],
        "max_service_wait": max((w["wait"] for w in waits), default=None),
        "details": {
            **{k: v[:50] for k, v in checks.items() if v},
            "violations": r["violations"][:50],
            "repeats": r["repeats"][:50],
            "not_through_an_entrance": missed[:50],
            "comings_and_goings": visits[:100],
        },
    }


def _kinds(world, ref: str | None) -> set[str]:
    """The categories of seat ``ref`` and of what it serves (a chair and its table)."""
    if not ref or ref not in world.objects:
        return set()
    return {world.objects[ref].kind, world.objects[world.anchor(ref)].kind}


# --- coherence checks ------------------------------------------------------------------------------
def coherence(run: Run, kb, activity: dict, role, anchor_of) -> dict[str, list | None]:
    """The four coherence checks of the story section, each as its findings (None: not applicable)."""
    skip = {c["id"] for c in activity["characters"] if c.get("user")}
    groups = [a for a in kb.activities.values() if a.kind == "group"]
    names = run.scene.by_name

    def where(name):
        o = names.get(name) if name else None
        return None if o is None else np.asarray(o.box.center[:2], float)

    def script_of(cid: str):
        if cid not in {c["id"] for c in activity["characters"]} or cid in skip:
            return None
        r = role(cid)
        return kb.script_for(r.scene_type, r.key)

    return {
        "lonely_joins": lonely_joins(activity, where, anchor_of, {a.lead_verb for a in groups if a.lead_verb}, skip),
        "split_groups": split_groups(activity, anchor_of, {a.verb for a in groups}, skip),
        "sleep_against_clock": sleep_against_clock(activity, skip),
        "services_out_of_order": services_out_of_order(activity, kb, script_of, skip),
    }


def _place(st: dict, anchor_of) -> str | None:
    """What a state does its activity at: its target object, else the table its seat serves."""
    t = (st.get("interaction") or {}).get("target")
    if t and not CHAR.match(t):
        return t
    ref = st.get("reference")
    return anchor_of(ref) if ref else None


def _asleep(st: dict | None) -> bool:
    return st is not None and (st.get("interaction") or {}).get("verb") in SLEEP


def lonely_joins(activity: dict, where, anchor_of, lead_verbs: set[str], skip: set[str]) -> list[dict]:
    """States joining (or aimed at) a partner who is not there (see the module docstring).
    ``where(name)``: an object's xy (None when unknown); ``lead_verbs``: group leaders' verbs."""
    bad = []
    for kf in activity["keyframes"]:
        by = {st["character"]: st for st in kf["states"]}
        for st in kf["states"]:
            c = st["character"]
            if c in skip or st.get("pose") == "absent":
                continue
            m = JOINS.match(st.get("thought") or "")
            target = (st.get("interaction") or {}).get("target")
            for x, joining in ((m.group(1), True) if m else (None, False), (target, False)):
                if not x or not CHAR.match(x) or x == c or (joining is False and m and x == m.group(1)):
                    continue
                o = by.get(x)
                problem = None
                if o is None or o.get("pose") == "absent":
                    problem = f"{x} is not in the scene"
                elif _asleep(o):
                    problem = f"{x} is asleep"
                elif joining:
                    verb, theirs = (st.get("interaction") or {}).get("verb"), (o.get("interaction") or {}).get("verb")
                    a, b = where(_place(st, anchor_of)), where(_place(o, anchor_of))
                    b = b if b is not None else where(o.get("reference"))
                    if verb != theirs and theirs not in lead_verbs:
                        problem = f"{x} does {theirs!r}, not {verb!r}"
                    elif a is not None and b is not None and float(np.linalg.norm(a - b)) > JOIN_REACH:
                        problem = f"{x} is at {_place(o, anchor_of)}, {float(np.linalg.norm(a - b)):.1f} m away"
                if problem:
                    bad.append({"character": c, "keyframe": kf["index"], "partner": x, "problem": problem})
    return bad


def split_groups(activity: dict, anchor_of, group_verbs: set[str], skip: set[str]) -> list[dict]:
    """Group activities whose members use different places in one keyframe (see the module docstring)."""
    party = {c["id"]: c.get("party") for c in activity["characters"]}
    bad = []
    for kf in activity["keyframes"]:
        states = [st for st in kf["states"] if st["character"] not in skip and st.get("pose") != "absent"]
        verb = {st["character"]: (st.get("interaction") or {}).get("verb") for st in states}
        root = {c: c for c in verb}

        def find(c, root=root):  # root bound now: find runs within this keyframe's iteration
            while root[c] != c:
                c = root[c]
            return c

        for st in states:  # one group: who joins whom doing the same, and a party doing a group verb
            m = JOINS.match(st.get("thought") or "")
            if m and m.group(1) in verb and verb[m.group(1)] == verb[st["character"]]:
                root[find(st["character"])] = find(m.group(1))
        first: dict[tuple, str] = {}
        for st in states:
            c = st["character"]
            if verb[c] in group_verbs and party.get(c):
                k = (party[c], verb[c])
                root[find(c)] = find(first.setdefault(k, c))
        groups: dict[str, list[dict]] = {}
        for st in states:
            groups.setdefault(find(st["character"]), []).append(st)
        for members in groups.values():
            places = sorted({p for p in (_place(st, anchor_of) for st in members) if p})
            if len(members) > 1 and len(places) > 1:
                bad.append(
                    {
                        "keyframe": kf["index"],
                        "members": sorted(st["character"] for st in members),
                        "verb": verb[members[0]["character"]],
                        "places": places,
                    }
                )
    return bad


def clock(activity: dict) -> list[int] | None:
    """Minutes of the day at each keyframe, from activity.json's time of day (a keyframe's
    ``time``, or the activity's ``time_of_day`` with ``minutes_per_keyframe``, "HH:MM"), or None."""

    def minutes(v) -> int | None:
        m = re.match(r"^\s*([0-9]{1,2}):([0-9]{2})", str(v)) if v is not None else None
        return int(m.group(1)) % 24 * 60 + int(m.group(2)) if m else None

    kfs = activity["keyframes"]
    each = [minutes(kf.get("time")) for kf in kfs]
    if all(t is not None for t in each):
        return each
    start = minutes(activity.get("time_of_day"))
    if start is None:
        return None
    step = float(activity.get("minutes_per_keyframe") or 30)
    return [int(start + step * i) % (24 * 60) for i in range(len(kfs))]


def sleep_against_clock(activity: dict, skip: set[str]) -> list[dict] | None:
    """Sleeping states at a waking hour (``AWAKE``) that are not said to be a nap; None without a clock."""
    times = clock(activity)
    if times is None:
        return None
    bad = []
    for kf, t in zip(activity["keyframes"], times):
        for st in kf["states"]:
            if st["character"] in skip or not _asleep(st) or not AWAKE[0] <= t < AWAKE[1]:
                continue
            if "nap" not in (st.get("thought") or "") and (st.get("interaction") or {}).get("verb") == "sleep":
                bad.append(
                    {"character": st["character"], "keyframe": kf["index"], "time": f"{t // 60:02d}:{t % 60:02d}"}
                )
    return bad


def services_out_of_order(activity: dict, kb, script_of, skip: set[str]) -> list[dict]:
    """Services whose answer is a step of the client's script that comes too early (see the
    module docstring). ``script_of(cid)``: the client's script or None."""
    answers = {verb: soc.answer for verb, soc in kb.social.items() if getattr(soc, "answer", None)}
    done: dict[str, set[str]] = {}
    seen: set[str] = set()
    bad = []
    for kf in activity["keyframes"]:
        now: dict[str, set[str]] = {}
        for st in kf["states"]:  # what each client does this keyframe (a first state implies what comes before)
            c, sc = st["character"], script_of(st["character"])
            step = sc.step_of((st.get("interaction") or {}).get("verb")) if sc else None
            if step is not None:
                now.setdefault(c, set()).update(sc.implied(step) if c not in seen else {step.name})
        for st in kf["states"]:
            c, it = st["character"], st.get("interaction") or {}
            x = it.get("target")
            if c in skip or not x or not CHAR.match(x) or it.get("verb") not in answers:
                continue
            sc = script_of(x)
            step = sc.step_of(answers[it["verb"]]) if sc else None
            if step is None or x not in seen:
                continue  # (a client met at the first keyframe is wherever its script has got to)
            missing = [a for a in step.after if a not in done.get(x, set())]
            if missing:
                bad.append(
                    {
                        "character": c,
                        "keyframe": kf["index"],
                        "client": x,
                        "service": it["verb"],
                        "problem": f"{x} has not done {', '.join(missing)} yet",
                    }
                )
        for c, names in now.items():
            done.setdefault(c, set()).update(names)
        seen |= {st["character"] for st in kf["states"] if st.get("pose") != "absent"}
    return bad
