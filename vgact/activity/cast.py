"""Who is in the scene: its type, how many characters its scale gives, their roles, parties and
own places — the first step of Task II, done from the knowledge base.

* Scene type (vgact/activity/venue.py): every type of roles.toml scores the scene by its object
  categories (``signs``) and room types (``rooms``); a type whose ``need`` is not met scores
  nothing; the best score wins, and below the type's ``min_score`` the scene is ``generic``.
* Head count per role: the role's ``count`` over the scene (seats at tables, desks, sleeping
  places, objects of a category), then a busy or quiet ``--brief`` scales the client roles.
  ``--characters N`` shares N out over the roles in the same proportions (every role with a
  default head count keeps at least one while N allows); ``--roles`` names the roles.
* Parties: a family is one party; customers come in parties seated together at one table.
* Own places ("home"): an employee's desk chair, a guest's seat at the party's table, a chef's
  stove, a family member's side of a bed — given once and kept, so that a character who leaves
  for a coffee comes back to the same desk.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace

from ..errors import BadInput
from .. import vocabulary
from . import coverage
from .knowledge import Count, Knowledge, Role, Scenario, SceneType
from .seats import Seats
from .venue import BriefInfo, TypeGuess, infer_scene_type, read_brief
from .world import Obj, World

__all__ = [
    "BriefInfo",
    "Cast",
    "Member",
    "TypeGuess",
    "build_cast",
    "cast_from_activity",
    "infer_scene_type",
    "parse_roles",
    "read_brief",
    "sharing_rule",
]


# --- head counts ----------------------------------------------------------------------------------


def _seats_at(world: World, kinds: tuple[str, ...]) -> int:
    if not kinds:
        return sum(o.sit for o in world.seats if o.kind not in world.kb.kinds("solo_seat"))
    seen: set[str] = set()
    for o in world.of_kind(*kinds):
        seen.update(world.seats_of(o.name))
    return sum(world.objects[s].sit for s in seen)


def workstations(world: World) -> list[tuple[str, str]]:
    """(seat, desk) pairs, one seat per desk and one desk per seat (desks with a computer first)."""
    return world.workstations


def default_count(role: Role, world: World) -> int:
    """The head count the scene's scale gives ``role`` (before the brief)."""
    c: Count = role.count
    n = c.base
    for k, f in c.per.items():
        n += f * world.count(k)
    if c.seats:
        n += c.seats * _seats_at(world, c.seats_at)
    if c.workstations:
        n += c.workstations * len(workstations(world))
    if c.sleep:
        n += c.sleep * sleeping_places(role, world)
    n = coverage.heads(role, world, n)  # (a role that uses whatever is there: enough people for it)
    return int(min(max(math.floor(n + 0.5), c.min), c.max))


def sleeping_places(role: Role, world: World) -> int:
    """People of ``role`` the beds sleep: one per bed, a second on a double bed for each couple
    a household of that size has (two beds and one double: a couple and a child)."""
    beds = world.of_kind(*world.kb.kind_list("sleeps"))
    n = sum(1 for o in beds if o.lie)
    couples = 0
    for _ in (o for o in beds if o.lie >= 2):
        if role.couples_among(n + 1) > couples:
            n += 1
            couples += 1
    return n


def sharing_rule(members: list["Member"]):
    """Who may lie beside whom: a couple of one party (Seats' ``may_share``)."""
    by_id = {m.id: m for m in members}

    def may_share(a: str, b: str) -> bool:
        ma, mb = by_id.get(a), by_id.get(b)
        return (
            ma is not None
            and mb is not None
            and ma.party is not None
            and ma.party == mb.party
            and ma.role.key == mb.role.key
            and ma.role.couple(ma.role_name, mb.role_name)
        )

    return may_share


def _apportion(weights: dict[str, float], total: int, keep_one: list[str]) -> dict[str, int]:
    """Share ``total`` out in proportion to ``weights`` (largest remainder), one each for ``keep_one`` first."""
    out = {k: 0 for k in weights}
    rest = total
    for k in keep_one:
        if rest > 0:
            out[k] += 1
            rest -= 1
    wsum = sum(max(weights[k] - (1 if k in keep_one else 0), 0) for k in weights)
    if rest <= 0:
        return out
    if wsum <= 0:
        wsum = len(weights)
        shares = {k: rest / wsum for k in weights}
    else:
        shares = {k: rest * max(weights[k] - (1 if k in keep_one else 0), 0) / wsum for k in weights}
    for k in weights:
        out[k] += int(math.floor(shares[k]))
    left = total - sum(out.values())
    for k in sorted(weights, key=lambda k: -(shares[k] - math.floor(shares[k])))[:left]:
        out[k] += 1
    return out


def parse_roles(text: str | None) -> list[tuple[str, int | None]]:
    """``"chef, waiter:2, customer:10"`` as [(name, count or None)]."""
    out = []
    for part in (text or "").split(","):
        part = part.strip()
        if not part:
            continue
        name, _, n = part.partition(":")
        name = name.strip()
        if n.strip():
            if not n.strip().isdigit() or int(n) < 1:
                raise BadInput(f"--roles {part!r}: the count after ':' must be a whole number >= 1 (e.g. waiter:2)")
            out.append((name, int(n)))
        else:
            out.append((name, None))
        if not name:
            raise BadInput(f"--roles {text!r}: a role name is empty — list names like 'chef,waiter:2,customer'")
    return out


# --- the cast -------------------------------------------------------------------------------------


@dataclass
class Member:
    """One character of the cast."""

    id: str
    role_name: str
    role: Role
    party: str | None = None
    home: str | None = None
    user: bool = False
    zone: frozenset[str] | None = None
    """Rooms (ids, or areas) a character of a secondary venue stays in (a barista in the café corner)."""
    arrives: bool = False
    """Comes in through the entrance at the first keyframe (a party's guests)."""

    def as_json(self) -> dict:
        d: dict = {"id": self.id, "role": self.role_name}
        if self.party:
            d["party"] = self.party
        if self.home:
            d["home"] = self.home
        if self.zone:
            d["zone"] = sorted(self.zone)
            d["venue"] = self.role.scene_type
        if self.user:
            d["user"] = True
        return d


@dataclass
class Cast:
    """The characters, with the reasoning written out."""

    members: list[Member]
    scene_type: str
    notes: list[str]
    celebrant: str | None = None
    """The character a scenario celebrates (a birthday)."""

    @property
    def by_id(self) -> dict[str, Member]:
        return {m.id: m for m in self.members}


def resolve_role(kb: Knowledge, stype: SceneType, name: str) -> Role:
    """The knowledge-base role that ``name`` means here (another type's role, or a stand-in)."""
    found = kb.roles_named(name, stype.name)
    if found:
        return found[0]
    fallback = stype.roles.get(stype.user_role) or next(iter(stype.roles.values()))
    return replace(fallback, names=(name,))


def plan_counts(
    world: World,
    kb: Knowledge,
    stype: SceneType,
    brief: BriefInfo,
    n: int | None,
    roles_opt: list[tuple[str, int | None]],
) -> tuple[list[tuple[Role, str, int]], list[str]]:
    """[(role, display name or '', count)] and the reasoning, from the scale, --brief, -n, --roles."""
    notes = []
    if roles_opt:
        rows = []
        for name, k in roles_opt:
            role = resolve_role(kb, stype, name)
            rows.append([role, name if vocabulary.phrase(name) not in (vocabulary.phrase(role.key),) else "", k])
        fixed = sum(k for _, _, k in rows if k)
        open_rows = [r for r in rows if r[2] is None]
        if n is not None:
            if fixed > n or (fixed == n and open_rows):
                raise BadInput(
                    f"--roles asks for at least {fixed + len(open_rows)} characters but --characters is {n} "
                    "— raise --characters or lower the counts"
                )
            rest = n - fixed
            if open_rows:
                w = {i: float(max(default_count(r[0], world), 1)) for i, r in enumerate(open_rows)}
                share = _apportion(w, rest, list(w))
                for i, r in enumerate(open_rows):
                    r[2] = share[i]
            elif rest:
                raise BadInput(
                    f"--roles gives {fixed} characters but --characters is {n} — make them agree, or "
                    "leave a role without a count to take the rest"
                )
        else:
            for r in open_rows:
                r[2] = 1
        notes.append("roles as given: " + ", ".join(f"{k} {nm or r.key}" for r, nm, k in rows))
        return [(r, nm, k) for r, nm, k in rows if k], notes
    counts = {}
    for key, role in stype.roles.items():
        c = default_count(role, world)
        if role.count.busy and brief.scale != 1.0:
            c = int(min(max(math.floor(c * brief.scale + 0.5), role.count.min), role.count.max))
        if key in brief.role_counts:
            c = brief.role_counts[key]
        counts[key] = c
    why = ", ".join(f"{c} {k}" for k, c in counts.items() if c)
    notes.append(f"from the scene's scale{' and the brief' if brief.notes else ''}: {why}")
    if n is not None and n != sum(counts.values()):
        keep = [k for k, c in counts.items() if c > 0 and not stype.roles[k].count.busy]
        keep += [k for k, c in counts.items() if c > 0 and stype.roles[k].count.busy]
        if not any(counts.values()):
            counts = {k: 1.0 for k in stype.roles}
        counts = _apportion({k: float(c) for k, c in counts.items()}, n, keep[:n])
        notes.append(f"--characters {n}: " + ", ".join(f"{c} {k}" for k, c in counts.items() if c))
    return [(stype.roles[k], "", c) for k, c in counts.items() if c], notes


def build_cast(
    world: World,
    kb: Knowledge,
    stype: SceneType,
    brief: BriefInfo,
    n: int | None,
    roles_opt: list[tuple[str, int | None]],
    rng: random.Random,
    user_role: str | None = None,
    user_places: list[tuple[str, str]] = (),
    also: tuple[tuple[str, frozenset], ...] = (),
) -> Cast:
    """The characters of a new activity: roles, parties, own places (see the module docstring).

    With ``user_role`` the user's avatar is character_0 (not counted in ``n``); ``user_places``
    (reference, pose) are where the avatar sits or lies at some point: nobody gets them as own place.
    ``also``: secondary venues with their rooms (TypeGuess.also), whose roles join the cast for
    those rooms, counted over those rooms alone (not when --roles or --characters fix the cast).
    """
    rows, notes = plan_counts(world, kb, stype, brief, n, roles_opt)
    zones: list[frozenset | None] = [None] * len(rows)
    if not roles_opt and n is None:
        for venue, keys in also:
            sub = world.only(keys)
            more, why = plan_counts(sub, kb, kb.scene_types[venue], BriefInfo(), None, [])
            more = [r for r in more if r[0].party != "all"]
            rows += more
            zones += [frozenset(keys)] * len(more)
            notes.append(f"{venue} in {', '.join(sorted(keys))}: " + why[0].split(": ", 1)[-1])
    members: list[Member] = []
    next_id = 0
    taken = None  # the user's role counts as one of the cast (a user who is the father: no second father)
    if user_role is not None:
        role = resolve_role(kb, stype, user_role)
        members.append(Member("character_0", user_role, role, user=True))
        next_id = 1
        for i, (r, display, k) in enumerate(rows):
            if r.key == role.key and k > 1 and not roles_opt:
                rows[i] = (r, display, k - 1)
                if (
                    vocabulary.phrase(user_role) == vocabulary.phrase(r.key) and r.names
                ):  # a plain "family": the household's first name
                    user_role = members[0].role_name = r.name_for(0, k)
                taken = (r.key, vocabulary.phrase(user_role), k)
                notes.append(f"the user's avatar is one {r.key} ({user_role})")
                break
    per_role: list[tuple[Role, list[Member], frozenset | None]] = []
    for (role, display, k), zone in zip(rows, zones):
        group = []
        names = [display or role.name_for(i, k) for i in range(k)]
        if taken and taken[0] == role.key:  # the names a household of this size has, less the user's
            full = [role.name_for(i, taken[2]) for i in range(taken[2])]
            if taken[1] in [vocabulary.phrase(x) for x in full]:
                full.pop([vocabulary.phrase(x) for x in full].index(taken[1]))
                names = full[:k]
        for i in range(k):
            group.append(Member(f"character_{next_id}", names[i], role, zone=zone))
            next_id += 1
        members.extend(group)
        per_role.append((role, group, zone))
    places = Seats(world)
    for role, group, _zone in per_role:  # (parties first: a couple shares a bed)
        if role.party == "all":
            for m in group + [u for u in members if u.user and u.role.key == role.key]:  # (the user is family too)
                m.party = role.key if role.key != "family" else "family"
    places.may_share = sharing_rule(members)
    for ref, pose in user_places:
        if pose in ("sitting", "lying") and ref in world.objects and places.room_left(ref, pose) > 0:
            places.put(ref, pose, "character_0")
    parties = 0
    for role, group, zone in sorted(per_role, key=lambda x: x[0].party == "groups"):  # (own places first:
        # parties seated anywhere take no sound engineer's chair at the console)
        here = world.only(zone) if zone else world
        _assign_homes(here, role, group, places, rng, notes)
        if role.party == "groups":
            parties = _seat_parties(here, role, group, places, rng, parties, notes)
    cast = Cast(members, stype.name, notes)
    if brief.scenario is not None:
        _stage_scenario(cast, brief.scenario)
    return cast


_YOUNGEST = ("son", "daughter", "resident", "wife", "husband", "mother", "father")


def _stage_scenario(cast: Cast, sc: Scenario) -> None:
    """A scenario's guests join the hosts' party and arrive at the entrance; its celebrant is the
    youngest of the family (else the first visitor)."""
    hosts = [m for m in cast.members if m.role.party == "all" and not m.user and m.role.key != "guest"]
    party = hosts[0].party if hosts else "party_guests"
    for m in cast.members:
        if m.role.key == "guest" and not m.user:
            m.party, m.arrives = party, True
    if sc.celebrant:
        pool = sorted(hosts, key=lambda m: (_YOUNGEST.index(m.role_name) if m.role_name in _YOUNGEST else 99, m.id))
        pool = pool or [m for m in cast.members if m.role.client and not m.user]
        if pool:
            cast.celebrant = pool[0].id
            cast.notes.append(f"{pool[0].id} ({pool[0].role_name}) is celebrated")


def _home_candidates(world: World, role: Role) -> list[tuple[str, str, str | None]]:
    """(place, pose, object it serves) candidates for a role's own places, in preference order."""
    out = []
    if role.home_pose == "sitting":
        if set(role.home_at) & (world.kb.kinds("work_at") | world.kb.kinds("work_on")):
            out += [(s, "sitting", d) for s, d in workstations(world)]
        for o in world.of_kind(*role.home_at):
            if o.sit:
                out.append((o.name, "sitting", None))
            for s in world.seats_of(o.name):
                out.append((s, "sitting", o.name))
    else:
        for o in world.of_kind(*role.home_at):
            if o.capacity(role.home_pose):
                out.append((o.name, role.home_pose, None))
    seen, uniq = set(), []
    for c in out:
        if c[0] not in seen:
            seen.add(c[0])
            uniq.append(c)
    return uniq


def _assign_homes(
    world: World, role: Role, group: list[Member], places: Seats, rng: random.Random, notes: list[str]
) -> None:
    if not role.home_at or role.party == "groups" or not group:
        return
    cands = _home_candidates(world, role)
    if role.home_pose == "sitting" and not set(role.home_at) & (world.kb.kinds("work_at") | world.kb.kinds("work_on")):
        rng.shuffle(cands)
    homeless = 0
    for m in group:
        for place, pose, _ in cands:
            if places.room_left(place, pose) > 0 and places.free(place, pose, m.id):
                places.put(place, pose, m.id)
                m.home = place
                break
        else:
            homeless += 1
    if homeless:
        what = "/".join(role.home_at)
        notes.append(
            f"{homeless} {role.key} {'members have' if homeless > 1 else 'member has'} no own place "
            f"({'no free ' + what if world.of_kind(*role.home_at) else 'the scene has no ' + what})"
        )


def _party_room(world: World, host: Obj, places: Seats) -> int:
    """The largest party ``host`` still seats together: its seats' room left (a bar: ones and twos)."""
    free = sum(places.room_left(s, "sitting") for s in world.seats_of(host.name))
    return min(free, 2) if host.kind in world.kb.kinds("pairs_only") else free


def _seat_parties(
    world: World, role: Role, group: list[Member], places: Seats, rng: random.Random, start: int, notes: list[str]
) -> int:
    """Split ``group`` into parties and seat each at one table (or the bar) with enough free seats."""
    sizes = role.party_sizes or (1.0,)
    hosts = world.of_kind(*role.home_at) if role.home_at else []
    left = list(group)
    k = start
    seated_at: list[tuple[str, int]] = []
    while left:
        size = rng.choices(range(1, len(sizes) + 1), weights=sizes)[0]
        most = max((_party_room(world, h, places) for h in hosts), default=0)
        size = min(size, len(left), most or size)  # (no party bigger than any table left: tables of two seat twos)
        party, left = left[:size], left[size:]
        k += 1
        pid = f"party_{k}"
        for m in party:
            m.party = pid if len(party) > 1 else None
        # the host with the fewest free seats that still takes the party (tables fill up evenly
        # from small to large; the bar takes ones and twos)
        options = []
        for h in hosts:
            free = [s for s in world.seats_of(h.name) if places.room_left(s, "sitting") > 0]
            cap = sum(places.room_left(s, "sitting") for s in free)
            if cap >= len(party):
                bar = h.kind in world.kb.kinds("pairs_only")
                if bar and len(party) > 2:
                    continue
                empty = all(places.room_left(s, "sitting") == world.objects[s].sit for s in world.seats_of(h.name))
                options.append((not empty and not bar, rng.random(), h.name, free))
        if not options:
            for h in hosts:
                free = [s for s in world.seats_of(h.name) if places.room_left(s, "sitting") > 0]
                if sum(places.room_left(s, "sitting") for s in free) >= len(party):
                    options.append((True, rng.random(), h.name, free))
        if not options:
            # no table takes them together: seat them wherever seats are left, else they stand
            for m in party:
                for s in world.seats:
                    if s.kind in world.kb.kinds("solo_seat"):
                        continue
                    if places.room_left(s.name, "sitting") > 0:
                        places.put(s.name, "sitting", m.id)
                        m.home = s.name
                        break
            continue
        options.sort(key=lambda o: (o[0], o[1]))
        _, _, host, free = options[0]
        seated_at.append((host, len(party)))
        for m in party:
            for s in free:
                if places.room_left(s, "sitting") > 0:
                    places.put(s, "sitting", m.id)
                    m.home = s
                    break
    if seated_at:
        notes.append(
            f"{role.key}s in {len(seated_at)} parties: "
            + ", ".join(f"{n} at {h}" for h, n in seated_at[:12])
            + (" ..." if len(seated_at) > 12 else "")
        )
    return k


def cast_from_activity(world: World, kb: Knowledge, stype: SceneType, data: dict) -> Cast:
    """The cast of an existing activity (``--extend``), its own places taken from the file or,
    where the file has none, from where each character was most often in a role's home."""
    members = []
    for c in data["characters"]:
        role = resolve_role(kb, stype, c["role"])
        zone = frozenset(c["zone"]) if c.get("zone") else None
        if zone is not None and c.get("venue") in kb.scene_types:  # a secondary venue's role
            role = next((r for r in kb.roles_named(c["role"], c["venue"]) if r.scene_type == c["venue"]), role)
        m = Member(c["id"], c["role"], role, c.get("party"), c.get("home"), bool(c.get("user")), zone)
        if m.home is not None and m.home not in world.objects:
            m.home = None
        if m.home is None and role.home_at and not m.user:
            seen: dict[str, int] = {}
            for kf in data["keyframes"]:
                for s in kf["states"]:
                    if s["character"] == m.id and s["pose"] == role.home_pose and s["reference"] in world.objects:
                        o = world.objects[s["reference"]]
                        near = {world.objects[x].kind for x in world.served_by(o.name)} | {o.kind}
                        if near & set(role.home_at):
                            seen[o.name] = seen.get(o.name, 0) + 1
            if seen:
                m.home = max(seen, key=lambda k: (seen[k], k))
        members.append(m)
    celebrant = (data.get("scenario") or {}).get("celebrant")
    return Cast(members, stype.name, ["the characters of the activity being extended"], celebrant)
