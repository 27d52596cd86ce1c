"""A character's state while the built-in reasoner plans, and the words its thoughts are made of."""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from .. import vocabulary


@dataclass
class St:
    """A character's state while planning; ``act`` is the activity it belongs to."""

    pose: str
    ref: str
    verb: str
    target: str | None
    thought: str
    act: str | None = None
    entrance: str | None = None
    """Absent (pose "absent", no reference): the entrance it arrives through or left by."""

    def key(self) -> tuple:
        return (self.pose, self.ref, self.verb, self.target)

    @property
    def absent(self) -> bool:
        """Not in the scene (not arrived yet, or gone)."""
        return self.pose == "absent"

    def as_json(self, cid: str) -> dict:
        out = {
            "character": cid,
            "pose": self.pose,
            "reference": self.ref,
            "interaction": {"verb": self.verb, "target": self.target},
            "thought": self.thought,
        }
        out["entrance"] = self.entrance if self.absent else None  # (the answer schema asks for it; None is dropped)
        return out

    @classmethod
    def from_json(cls, s: dict) -> "St":
        i = s.get("interaction") or {}
        ref = None if s["pose"] == "absent" else s.get("reference")  # (an absent one's reference is ignored)
        return cls(
            s["pose"], ref, i.get("verb") or "", i.get("target"), s.get("thought", ""), entrance=s.get("entrance")
        )


@dataclass
class PlanState:
    """The built-in reasoner's planning state: who is where doing what since when, who is tied to
    whom, what each service has done. The reasoner rebuilds it from the keyframes so far before
    each keyframe it plans (its fields, all declared here); its behaviours (behaviours.py) and
    visits (visits.py) read and update it through the planner they are given."""

    history: list[dict] = field(default_factory=list)
    """The keyframes before the one being planned (activity.json's)."""
    ids: list[str] = field(default_factory=list)
    """The characters planned in this keyframe (visitors away, leaving or arriving are planned apart)."""
    cur: dict[str, St] = field(default_factory=dict)
    """Each character's current state (its last keyframe's), with the activity it belongs to."""
    dwell: dict[str, int] = field(default_factory=dict)
    """For how many keyframes each character has held its current state."""
    resume: dict[str, St | None] = field(default_factory=dict)
    """What each character goes back to after a short trip or a word (None: nothing)."""
    stayed: set[str] = field(default_factory=set)
    """Who kept their place through their last change."""
    recent: dict[str, set[str]] = field(default_factory=dict)
    """Each character's activities of late (not chosen again at once)."""
    lead: dict[str, str] = field(default_factory=dict)
    """character -> the one it answers or listens to (it changes when that one does)."""
    served: dict[str, int] = field(default_factory=dict)
    """client -> the keyframe it was last served in."""
    had_service: set[str] = field(default_factory=set)
    """Who has had their service (examined, had a haircut, paid): its role's ``after`` from then on."""
    progress: dict = field(default_factory=dict)
    """character -> its script's progress (story.Progress); empty at the first keyframe."""
    done_once: set[str] = field(default_factory=set)
    """The brief's once-only acts done already (the cake brought)."""
    planned: dict[str, St] = field(default_factory=dict)
    """The states of the last keyframe planned so far (the party around, what changes nearby);
    kept until the next keyframe's replace them, as thoughts of a user's state read them first."""
    calls: list[str] = field(default_factory=list)
    """The staff called to a waiting client in this keyframe."""
    called_to: dict[str, str] = field(default_factory=dict)
    """A called staff member -> the client it is called to (activity/service.py)."""
    rng: random.Random = field(default_factory=lambda: random.Random(0))
    """The chunk's random draws (seeded by the reasoner per chunk)."""
    starting: bool = False
    """Planning the first keyframe (nobody walks from anywhere)."""
    index: int | None = None
    """The keyframe being planned (the clock's: planner.repertoire)."""


def gerund(verb: str) -> str:
    """``read`` -> ``reading``, ``use computer`` -> ``using computer``, ``sit`` -> ``sitting``."""
    words = verb.split()
    if not words:
        return verb
    w = words[0]
    if w in vocabulary.doubled():
        g = w + w[-1] + "ing"
    elif w.endswith("ie"):
        g = w[:-2] + "ying"
    elif w.endswith("e") and not w.endswith(("ee", "ye", "oe")):
        g = w[:-1] + "ing"
    else:
        g = w + "ing"
    return " ".join([g] + words[1:])


def third(verb: str) -> str:
    """``read`` -> ``reads``, ``watch tv`` -> ``watches tv``."""
    words = verb.split()
    if not words:
        return verb
    w = words[0]
    if w.endswith(("s", "sh", "ch", "x", "z")):
        t = w + "es"
    elif w.endswith("y") and len(w) > 1 and w[-2] not in "aeiou":
        t = w[:-1] + "ies"
    else:
        t = w + "s"
    return " ".join([t] + words[1:])
