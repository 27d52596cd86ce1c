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
* ``keeps_share``: thoughts that begin with "keeps" / states after the first keyframe.
A user avatar's states are not counted.
"""

from __future__ import annotations

from .activity import _world
from .context import Run, share


def score(run: Run, cfg) -> dict:
    """The story section (see the module docstring)."""
    from ..activity import cast as castmod
    from ..activity import knowledge, story

    activity = run.get("activity.json")
    world = _world(run)
    kb = knowledge.load(run.stage_settings("activity").get("knowledge") or None)
    stype = kb.scene_types.get(activity.get("scene_type") or "generic", kb.scene_types["generic"])
    chars = {c["id"]: c for c in activity["characters"]}

    def role(cid: str):
        c = chars[cid]
        venue = kb.scene_types.get(c.get("venue") or "", stype)
        return castmod.resolve_role(kb, venue, c["role"])

    r = story.story(kb, activity, lambda c: role(c).scene_type, lambda c: role(c).key,
                    lambda ref: world.anchor(ref) if ref in world.objects else ref)
    hits, n = r["interplay"]
    why, changes = r["reasoned"]
    keeps, later = r["keeps"]
    return {
        "status": "scored",
        "precondition_violations": len(r["violations"]),
        "repeated_steps": len(r["repeats"]),
        "interplay": share(hits, n),
        "reasoned_changes": share(why, changes),
        "keeps_share": share(keeps, later),
        "details": {"violations": r["violations"][:50], "repeats": r["repeats"][:50]},
    }
