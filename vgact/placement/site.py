"""The scene as the optimiser sees it: object boxes as arrays, the walkable floor, seats.

Standing characters belong on free floor that a person can reach: cells of the floor grid at
least a body radius (and a cell) from furniture, walls and the floor's edge, in a connected region of
useful size (a pocket behind a sofa is not reachable). ``penalty`` holds, for every cell, how
far it is from that region (0 inside), which the collision term reads.

Reachability: two free cells are in the same walkable component when a person can walk from
one to the other on floor at least ``PASS_CLEARANCE`` from obstacles (a 0.4 m gap is passable
sideways; animate's tightest path search passes 0.3 m, so whatever place calls connected,
animate can walk). :meth:`restrict` keeps the region to one component (see
:mod:`vgact.placement.reach`), after which every standing cell, every seat's approach (reachable
floor within ``APPROACH`` of the sitting point, the way animate steps out) and every bed's side
lies in it.
"""

from __future__ import annotations

import weakref
from functools import cached_property

import numpy as np
from scipy import ndimage

from .. import floorplan
from ..scene import Scene
from .sitting import SeatPredictor, Spot, feet_clear

MIN_REGION_M2 = 2.0  # free-floor regions smaller than this (and than 10% of the largest) are pockets
PASS_CLEARANCE = 0.2  # metres from obstacles along a walk that joins two places (see above)
APPROACH = 0.9  # metres from a sitting point to reachable floor, at most (one steps out sideways from a desk)
BED_SIDE = 1.0  # metres from a bed's (sofa's) footprint to reachable floor, at most


WALK_RESOLUTION, WALK_CLEARANCE = 0.1, 0.25  # animate's [animate] grid_resolution and clearance defaults


_COMPONENTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # walk grid -> its components


def walk_components(walk) -> tuple[np.ndarray, np.ndarray]:
    """The walk grid's components at its tightest clearance (the last of ``walk.levels()``, where
    animate's path search goes when all else fails; a looser level's components lie inside
    these), 8-connected as its search moves: the labels per cell and the area of each label (m²)."""
    if walk not in _COMPONENTS:
        labels, _ = ndimage.label(walk.walkable(walk.levels()[-1]), structure=np.ones((3, 3), bool))
        _COMPONENTS[walk] = (labels, np.bincount(labels.ravel()) * walk.resolution**2)
    return _COMPONENTS[walk]


def main_labels(walk) -> frozenset[int]:
    """The walk grid's components that are not pockets (as the site's free floor: at least
    ``MIN_REGION_M2``, or the largest where none is, and a tenth of the largest)."""
    _, area = walk_components(walk)
    if len(area) < 2:
        return frozenset()
    largest = area[1:].max()
    return frozenset(int(k) for k in np.flatnonzero(area >= max(min(MIN_REGION_M2, largest), 0.1 * largest)) if k)


def step_out(walk, xy, facing: float | None, reference: str | None, main: frozenset[int] | None = None):
    """Where animate's walk grid lets a character seated at ``xy`` on ``reference`` (``facing``
    its yaw; None: lying) step out to, trying its tighter clearances in turn as animate's planner
    does; None where there is none (animate's "no free floor to step out to") or where that point
    lies off the walk grid's components ``main`` (None: :func:`main_labels`): a pocket no walk
    leaves (a bed's free side a chair cuts off). Place keeps only the seat and bed spots this
    finds a step for."""
    own = walk.seat_objects(xy, reference)
    for level in walk.levels():
        p = walk.step_out(xy, facing=facing, own=own, clearance=level)
        if p is not None:  # (animate takes the first it finds: that one must join the rest)
            labels, _ = walk_components(walk)
            return p if int(labels[walk.cell(p)]) in (main_labels(walk) if main is None else main) else None
    return None


class Site:
    """Object geometry, the floor penalty field and per-object seats and standing cells."""

    def __init__(
        self,
        scene: Scene,
        predictor: SeatPredictor,
        body_radius: float = 0.22,
        resolution: float = 0.05,
        affordances=None,
    ):
        self.scene = scene
        self.predictor = predictor
        self.affordances = affordances
        """affordances.json (vgact.affordance.Affordances): the seats and capacities; None: the predictor's."""
        self.body_radius = body_radius
        self.grid = floorplan.build(scene, resolution)
        self.walls = floorplan.build(scene, resolution, include_objects=False)
        self.res = resolution
        self.origin = self.grid.origin.astype(float)
        # one cell more than the body radius: the grid's distances are between cell centres
        free = self.grid.free(body_radius + resolution)
        labels, n = ndimage.label(free)
        if n:
            sizes = np.bincount(labels.ravel())[1:] * resolution**2
            largest = sizes.max()
            keep = np.flatnonzero(sizes >= max(min(MIN_REGION_M2, largest), 0.1 * largest)) + 1
            self.region = np.isin(labels, keep)
        else:
            self.region = free
        # walkable components: 8-connected, as animate's path search moves
        passable = self.grid.free(PASS_CLEARANCE) | self.region
        comp, _ = ndimage.label(passable, structure=np.ones((3, 3), bool))
        self.component = np.where(self.region, comp, 0)
        self.home: int | None = None
        self._fields()
        objs = scene.objects
        self.names = [o.name for o in objs]
        self.index = {o.name: k for k, o in enumerate(objs)}
        self.center = np.array([o.box.center[:2] for o in objs], float).reshape(-1, 2)
        self.right = np.array([o.box.right for o in objs], float).reshape(-1, 2)
        self.front = np.array([o.box.front for o in objs], float).reshape(-1, 2)
        self.half = np.array([[o.box.size[0] / 2, o.box.size[1] / 2] for o in objs], float).reshape(-1, 2)
        self._spots: dict[str, dict[str, list[Spot]]] = {}
        self._cells: dict[tuple[str, float], np.ndarray] = {}

    def _fields(self) -> None:
        if self.region.any():
            dist, idx = ndimage.distance_transform_edt(~self.region, return_indices=True)
            self.penalty = (dist * self.res).astype(np.float64)
            self._nearest = idx
        else:  # no floor at all: every place is as bad as any other
            self.penalty = np.ones(self.region.shape)
            self._nearest = None

    # -- reachability ---------------------------------------------------------------------------

    def components(self) -> dict[int, float]:
        """The walkable components holding free standing floor: label -> area in m²."""
        labels, counts = np.unique(self.component[self.component > 0], return_counts=True)
        return {int(k): float(c) * self.res**2 for k, c in zip(labels, counts)}

    def restrict(self, label: int) -> None:
        """Keep only walkable component ``label``: standing cells, seat approaches and bed sides in it."""
        self.region = self.region & (self.component == label)
        self.home = int(label)
        self._fields()
        self.__dict__.pop("region_xy", None)
        self.__dict__.pop("_walk_home", None)
        self._spots.clear()
        self._cells.clear()

    def component_of(self, xy: np.ndarray) -> np.ndarray:
        """The walkable component of each point's nearest standing cell (0 where there is none)."""
        if self._nearest is None:
            return np.zeros(len(np.atleast_2d(xy)), int)
        row, col, _ = self.cells_of(np.atleast_2d(xy))
        rr, cc = self._nearest[0][row, col], self._nearest[1][row, col]
        return self.component[rr, cc]

    def reachable(self, name: str, pose: str, stand_reach: float) -> bool:
        """Whether a character on the region can take ``pose`` at object ``name``."""
        if pose == "standing":
            return len(self.cells_near(name, stand_reach)) > 0
        return bool(self.spots(name)["sitting" if pose == "sitting" else "lying"])

    # -- floor ----------------------------------------------------------------------------------

    def cells_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows, columns (clipped) and the distance outside the grid, for world points (N, 2)."""
        c = np.floor((xy - self.origin) / self.res).astype(np.int64)
        h, w = self.penalty.shape
        cc = np.minimum(np.maximum(c, 0), (w - 1, h - 1))  # one clip for both axes (this runs every step)
        outside = np.abs(c - cc).sum(1) * self.res
        return cc[:, 1], cc[:, 0], outside

    def floor_penalty(self, xy: np.ndarray) -> np.ndarray:
        """Metres from each point to reachable free floor (0 on it)."""
        row, col, outside = self.cells_of(xy if isinstance(xy, np.ndarray) and xy.ndim == 2 else np.atleast_2d(xy))
        return self.penalty[row, col] + outside

    @cached_property
    def region_xy(self) -> np.ndarray:
        """World centres of every reachable free cell, (M, 2)."""
        rc = np.argwhere(self.region)
        return self.origin + (rc[:, ::-1] + 0.5) * self.res

    def nearest_free(self, xy: np.ndarray) -> np.ndarray:
        """The centre of the reachable free cell nearest to each point."""
        xy = np.atleast_2d(xy)
        if self._nearest is None:
            return xy.copy()
        row, col, _ = self.cells_of(xy)
        rr, cc = self._nearest[0][row, col], self._nearest[1][row, col]
        return self.origin + (np.c_[cc, rr] + 0.5) * self.res

    def box_distance(self, xy: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Distance from points (N, 2) to the footprints of objects ``k`` (N,) (0 inside)."""
        d = xy - self.center[k]
        lx = np.einsum("ij,ij->i", d, self.right[k])
        ly = np.einsum("ij,ij->i", d, self.front[k])
        qx = np.maximum(np.abs(lx) - self.half[k, 0], 0.0)
        qy = np.maximum(np.abs(ly) - self.half[k, 1], 0.0)
        return np.hypot(qx, qy)

    def cells_near(self, name: str, radius: float) -> np.ndarray:
        """Reachable free cells within ``radius`` of an object's footprint (world xy, (M, 2))."""
        key = (name, round(radius, 3))
        if key not in self._cells:
            k = self.index[name]
            pts = self.region_xy
            if len(pts):
                lo = (
                    self.center[k]
                    - np.abs(self.right[k]) * self.half[k, 0]
                    - np.abs(self.front[k]) * self.half[k, 1]
                    - radius
                )
                hi = (
                    self.center[k]
                    + np.abs(self.right[k]) * self.half[k, 0]
                    + np.abs(self.front[k]) * self.half[k, 1]
                    + radius
                )
                box = np.all((pts >= lo) & (pts <= hi), axis=1)
                cand = pts[box]
                d = self.box_distance(cand, np.full(len(cand), k))
                cand = cand[d <= radius]
            else:
                cand = pts
            self._cells[key] = cand
        return self._cells[key]

    # -- seats ----------------------------------------------------------------------------------

    def spots(self, name: str) -> dict[str, list[Spot]]:
        """The sitting and lying spots of an object (sitting spots whose feet would be in a wall dropped)."""
        if name not in self._spots:
            if self.affordances is not None and name in self.affordances.objects:  # (feet already clear)
                sit, lie = self.affordances.spots(name, "sitting"), self.affordances.spots(name, "lying")
            else:
                obj = self.scene.by_name[name]
                sit = self.predictor.sitting(obj)
                clear = feet_clear(sit, self.walls)
                if any(clear):
                    sit = [s for s, ok in zip(sit, clear) if ok]
                lie = self.predictor.lying(obj)
            if self.home is not None:  # only seats one can walk up to from the region, and step out of
                main = self.walk_home()
                if sit:
                    hips = np.array([s.position[:2] for s in sit])
                    sit = [s for s, d in zip(sit, self.floor_penalty(hips)) if d <= APPROACH]
                    sit = [s for s in sit if step_out(self.walk_grid(), s.position[:2], s.yaw, name, main) is not None]
                if lie and not len(self.cells_near(name, BED_SIDE)):
                    lie = []
                lie = [s for s in lie if step_out(self.walk_grid(), s.position[:2], None, name, main) is not None]
            self._spots[name] = {"sitting": sit, "lying": lie}
        return self._spots[name]

    def walk_grid(self):
        """Animate's walk grid of this scene (its default resolution and clearance), made once."""
        if "_walk" not in self.__dict__:
            from ..animation.paths import WalkGrid

            self.__dict__["_walk"] = WalkGrid(self.scene, WALK_RESOLUTION, WALK_CLEARANCE)
        return self.__dict__["_walk"]

    def walk_home(self) -> frozenset[int]:
        """The walk grid's components (:func:`walk_components`) that hold the site's home region:
        a step out of a seat must land there to walk to the others."""
        if "_walk_home" not in self.__dict__:
            walk = self.walk_grid()
            labels, _ = walk_components(walk)
            rc = walk.grid.to_cell(self.region_xy) if len(self.region_xy) else np.zeros((0, 2), int)
            self.__dict__["_walk_home"] = frozenset(int(k) for k in np.unique(labels[rc[:, 0], rc[:, 1]]) if k)
        return self.__dict__["_walk_home"]

    def sitting(self, name: str) -> list[Spot]:
        return self.spots(name)["sitting"] if name in self.scene.by_name else []

    def lying(self, name: str) -> list[Spot]:
        return self.spots(name)["lying"] if name in self.scene.by_name else []

    def capacity(self, name: str, pose: str) -> int:
        """How many characters take ``pose`` (sitting, lying) at ``name`` at once: its reachable
        spots, capped by affordances.json's capacity where the site has one."""
        n = len(self.sitting(name) if pose == "sitting" else self.lying(name))
        if self.affordances is not None and name in self.affordances.objects:
            n = min(n, self.affordances.capacity(name, pose))
        return n
