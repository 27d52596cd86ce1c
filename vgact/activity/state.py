"""A character's state while the built-in reasoner plans, and the words its thoughts are made of."""

from __future__ import annotations

from dataclasses import dataclass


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
        out = {"character": cid, "pose": self.pose, "reference": self.ref,
               "interaction": {"verb": self.verb, "target": self.target}, "thought": self.thought}
        out["entrance"] = self.entrance if self.absent else None  # (the answer schema asks for it; None is dropped)
        return out

    @classmethod
    def from_json(cls, s: dict) -> "St":
        i = s.get("interaction") or {}
        return cls(s["pose"], s.get("reference"), i.get("verb") or "", i.get("target"), s.get("thought", ""),
                   entrance=s.get("entrance"))


_DOUBLE = {"sit", "cut", "get", "put", "run", "swim", "set", "chat", "shop", "plan", "stop", "jog", "mop", "nap", "hug"}


def gerund(verb: str) -> str:
    """``read`` -> ``reading``, ``use computer`` -> ``using computer``, ``sit`` -> ``sitting``."""
    words = verb.split()
    if not words:
        return verb
    w = words[0]
    if w in _DOUBLE:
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
