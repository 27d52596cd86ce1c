"""`make bench`: speed and quality figures of the stages, written as JSON.

    python -m vgact.bench bench/results.json [--fixtures tiny,apartment,...]

Each section records its own wall times; compare figures only within one run (the machines are
noisy). Later stages add their sections here.
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path

from . import __version__, io
from .stages import Context
from .workdir import Workdir

FIXTURES = ["tiny", "apartment", "restaurant", "office", "barbershop", "bar"]


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def bench_views(root: Path, fixtures: list[str], tmp: Path) -> dict:
    """areas + render-views per fixture: wall times, per-view time, cover size vs the exact optimum."""
    from .views.selection import greedy_cover, optimal_cover
    from .stages import areas, render_views

    out = {}
    for name in fixtures:
        scene = root / "fixtures" / name
        if not (scene / "scene.json").exists():
            continue
        work = tmp / name
        t0 = time.perf_counter()
        areas.run(work, areas.AreasConfig(), Context(options={"scene": scene}))
        t1 = time.perf_counter()
        render_views.run(work, render_views.RenderConfig(), Context(seed=0))
        t2 = time.perf_counter()
        views = io.read_json(work / "views.json", "views")
        cover = [{m["object"] for m in c["marks"]} for c in views["candidates"]]
        greedy = greedy_cover(cover)
        opt = optimal_cover(cover)
        n_cand = len(views["candidates"])
        covered = set().union(*(cover[i] for i in views["selected"]))
        out[name] = {
            "objects": len(io.read_json(work / "scene.json")["objects"]),
            "areas": len(io.read_json(work / "areas.json")["areas"]),
            "areas_s": round(t1 - t0, 3),
            "render_views_s": round(t2 - t1, 3),
            "candidates": n_cand,
            "per_view_ms": round(1000 * (t2 - t1) / max(n_cand, 1), 1),
            "selected": len(views["selected"]),
            "greedy_cover": len(greedy),
            "optimal_cover": len(opt),
            "greedy_over_optimal": round(len(greedy) / max(len(opt), 1), 3),
            "objects_coverable": len(set().union(*cover)),
            "objects_covered": len(covered),
            "uncovered": len(views["uncovered"]),
            "view_graph_components": len(views["view_graph"]["components"]),
        }
        _log(f"views {name}: {out[name]}")
    return out


def bench_place(root: Path, fixtures: list[str], tmp: Path, da_keyframes: int = 1) -> dict:
    """place per fixture on its scripted activity (vgact.placement.scripted): time per keyframe and
    in total, constraints satisfied, overlaps; and scipy's dual_annealing on the same groups and
    objective (the first ``da_keyframes`` keyframes) as the reference optimiser."""
    import numpy as np

    from .placement import anneal, scripted, solve
    from .placement.problem import compile_keyframe, group_costs
    from .stages import areas, place

    cfg = place.PlaceConfig()
    out = {}
    for name in fixtures:
        scene = root / "fixtures" / name
        if not (scene / "scene.json").exists() or name not in scripted.ACTIVITIES:
            continue
        work = tmp / f"place-{name}"
        areas.run(work, areas.AreasConfig(), Context(options={"scene": scene}))
        io.write_json(work / "activity.json", scripted.activity(name), "activity")
        t0 = time.perf_counter()
        place.run(work, cfg, Context(seed=0, force=True))
        stage_s = time.perf_counter() - t0
        # the placement alone, keyframe by keyframe, without file writing and plans
        from .placement import knowledge as kb
        from .placement.sitting import predictor
        from .placement.site import Site
        from .scene import load_scene

        sc = load_scene(work / "scene.json", check_meshes=False)
        knowledge = kb.load()
        t1 = time.perf_counter()
        site = Site(sc, predictor(cfg.seat_predictor, knowledge), cfg.body_radius, cfg.grid_resolution)
        site_s = time.perf_counter() - t1
        cons = io.read_json(work / "constraints.json", "constraints")
        placed, prev, per_kf = [], None, []
        for kf in cons["keyframes"]:
            t = time.perf_counter()
            prev = solve.place_keyframe(site, kf, cons["spots"], cfg, 0, None, prev)
            per_kf.append(time.perf_counter() - t)
            placed.append(prev)
        rows = [v for p in placed for v in p.scores["rows"].values()]
        overlaps = furniture = 0
        clearance = float("inf")
        for p in placed:
            P, s = p.problem, p.state
            c = P.discs(s.xy, s.body)
            for i in range(P.n):
                for j in range(i + 1, P.n):
                    ri, rj = P.disc_r[i], P.disc_r[j]
                    d = np.linalg.norm(c[i][:, None] - c[j][None], axis=2) - (ri[:, None] + rj[None])
                    gap = float(np.min(np.where((ri[:, None] > 0) & (rj[None] > 0), d, np.inf)))
                    clearance = min(clearance, gap)
                    overlaps += gap < -1e-3
            stand = np.flatnonzero(P.pose == 0)
            furniture += int(np.sum(site.floor_penalty(s.xy[stand]) > 0)) if len(stand) else 0
        # the reference: dual_annealing per group, against our batch on the same groups
        ours_cost = da_cost = ours_s = da_s = 0.0
        groups = worse = 0
        for kf in cons["keyframes"][:da_keyframes]:
            rng = np.random.default_rng([0, kf["index"]])
            P = compile_keyframe(site, kf, cons["spots"], cfg)
            s0 = anneal.initial_state(P, rng)
            t = time.perf_counter()
            best, cost, _ = anneal.anneal(P, s0, rng, cfg)
            ours_s += time.perf_counter() - t
            for g, gid in enumerate(P.group_ids):
                Pg = compile_keyframe(site, kf, cons["spots"], cfg, only={gid})
                base = anneal.initial_state(Pg, np.random.default_rng(g))
                bounds, _ = anneal.decode_vector(Pg, base)
                if not bounds:
                    continue
                ours = float(group_costs(P, best)[g])
                theirs, secs, _ = anneal.dual_annealing(Pg, base, seed=g)
                groups += 1
                ours_cost += ours
                da_cost += theirs
                da_s += secs
                worse += ours > theirs + 1e-3
        # how one keyframe's annealing time grows with its number of groups
        kf = max(cons["keyframes"], key=lambda k: len(k["groups"]))
        scaling = {}
        ids = [g["id"] for g in kf["groups"]]
        for m in sorted({max(1, len(ids) // 4), max(1, len(ids) // 2), len(ids)}):
            P = compile_keyframe(site, kf, cons["spots"], cfg, only=set(ids[:m]))
            rng = np.random.default_rng(0)
            s0 = anneal.initial_state(P, rng)
            t = time.perf_counter()
            anneal.anneal(P, s0, rng, cfg)
            scaling[str(m)] = round(1000 * (time.perf_counter() - t), 1)
        kfs = len(placed)
        out[name] = {
            "characters": len(cons["keyframes"][0]["characters"]),
            "keyframes": kfs,
            "groups_per_keyframe": round(sum(len(k["groups"]) for k in cons["keyframes"]) / kfs, 1),
            "stage_s": round(stage_s, 3),
            "site_s": round(site_s, 3),
            "placement_s": round(sum(per_kf), 3),
            "per_keyframe_ms": round(1000 * sum(per_kf) / kfs, 1),
            "max_keyframe_ms": round(1000 * max(per_kf), 1),
            "constraints": len(rows),
            "satisfied_share": round(sum(v < cfg.satisfied for v in rows) / max(len(rows), 1), 4),
            "character_overlaps": int(overlaps),
            "standing_in_furniture": int(furniture),
            "min_clearance_m": round(clearance, 3) if clearance != float("inf") else None,
            "warnings": sum(len(p.warnings) for p in placed),
            "anneal_ms_by_groups": scaling,
            "reference": {"keyframes": min(da_keyframes, kfs), "groups": groups,
                          "ours_cost": round(ours_cost, 4), "dual_annealing_cost": round(da_cost, 4),
                          "groups_where_ours_worse": int(worse),
                          "ours_s": round(ours_s, 3), "dual_annealing_s": round(da_s, 3),
                          "time_ratio": round(ours_s / da_s, 4) if da_s else None},
        }
        _log(f"place {name}: {out[name]}")
    return out


def bench_activity(root: Path, fixtures: list[str], tmp: Path) -> dict:
    """activity with the built-in reasoner per fixture: generation time (the whole stage: reading,
    planning, checking, writing) and validity for 8 and 32 keyframes, and the office with 40
    characters and 8 keyframes. Reuses the views bench's work dirs when they are there (the scene
    graph from the views); otherwise the scene graph comes from walking distances alone."""
    from collections import Counter

    from .activity import knowledge
    from .activity.check import check_activity
    from .activity.world import World
    from .llm import ModelConfig
    from .stages import activity, areas, scene_graph

    empty = {"schema": "vgact.views/1", "image_size": [640, 480], "candidates": [], "selected": [],
             "view_graph": {"edges": [], "components": []}, "uncovered": []}
    runs = [(name, 8, 0) for name in fixtures] + [(name, 32, 0) for name in fixtures]
    if "office" in fixtures:
        runs.append(("office", 8, 40))
    out: dict = {}
    for name, n_kf, n_chars in runs:
        scene = root / "fixtures" / name
        if not (scene / "scene.json").exists():
            continue
        work = tmp / name
        if not (work / "scene_graph.json").exists():
            if (work / "views.json").exists():
                how = "views"
            else:
                work = tmp / f"activity-{name}"
                areas.run(work, areas.AreasConfig(), Context(force=True, options={"scene": scene}))
                io.write_json(work / "views.json", empty, "views")
                how = "walks"
            scene_graph.run(work, scene_graph.SceneGraphConfig(), Context(model=ModelConfig(), force=True))
            (work / ".graph_from").write_text(how)
        cfg = activity.ActivityConfig(keyframes=n_kf, characters=n_chars)
        t0 = time.perf_counter()
        activity.run(work, cfg, Context(seed=0, model=ModelConfig(), force=True))
        dt = time.perf_counter() - t0
        data = io.read_json(work / "activity.json", "activity")
        world = World.from_artifacts(knowledge.load(), io.read_json(work / "scene.json"),
                                     io.read_json(work / "areas.json"), io.read_json(work / "scene_graph.json"))
        errors = check_activity(world, data)
        moves = sum(1 for kf in data["keyframes"] for s in kf["states"] if "path" in s)
        key = f"{name}_{n_kf}kf" + (f"_{n_chars}chars" if n_chars else "")
        out[key] = {"seconds": round(dt, 3), "valid": not errors, "errors": len(errors),
                    "scene_type": data["scene_type"], "characters": len(data["characters"]),
                    "roles": dict(sorted(Counter(c["role"] for c in data["characters"]).items())),
                    "keyframes": len(data["keyframes"]), "changed_share": round(activity.changed_share(data), 3),
                    "moves": moves, "scene_graph_from": (work / ".graph_from").read_text()}
        _log(f"activity {key}: {out[key]}")
    if "office_8kf_40chars" in out:
        out["office_40_characters_under_2s"] = out["office_8kf_40chars"]["seconds"] < 2.0
    return out


def bench_animate(root: Path, fixtures: list[str], tmp: Path, pairs: int = 40) -> dict:
    """animate per fixture: the path search (scikit-image's MCP_Geometric, as animate uses it)
    against networkx's astar_path on the same 8-connected walk grid — time per path and path
    length for the same random start/goal pairs — and the whole stage on the place bench's work
    dir (its scripted activity and placement; placed here when that bench did not run)."""
    import math

    import networkx as nx
    import numpy as np

    from .animation.paths import WalkGrid
    from .placement import scripted
    from .scene import load_scene
    from .stages import animate, areas, place

    cfg = animate.AnimateConfig()
    out = {}
    for name in fixtures:
        scene_dir = root / "fixtures" / name
        if not (scene_dir / "scene.json").exists():
            continue
        grid = WalkGrid(load_scene(scene_dir), cfg.grid_resolution, cfg.clearance)
        mask = grid.walkable()
        labels = grid._level(grid.clearance)[4]
        biggest = np.bincount(labels[mask]).argmax()
        cells = np.argwhere(labels == biggest)
        rng = np.random.default_rng(0)
        t = time.perf_counter()
        g = grid.networkx_graph()
        graph_s = time.perf_counter() - t
        ours_s = theirs_s = ours_m = theirs_m = 0.0
        same = 0
        for _ in range(pairs):
            a, b = (tuple(int(v) for v in cells[i]) for i in rng.integers(len(cells), size=2))
            t = time.perf_counter()
            p = grid.grid_path(a, b, grid.clearance)
            ours_s += time.perf_counter() - t
            t = time.perf_counter()
            q = nx.astar_path(g, a, b, heuristic=lambda u, v: math.dist(u, v), weight="weight")
            theirs_s += time.perf_counter() - t
            lp = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) * grid.resolution
            lq = float(np.linalg.norm(np.diff(np.array(q), axis=0), axis=1).sum()) * grid.resolution
            ours_m, theirs_m = ours_m + lp, theirs_m + lq
            same += abs(lp - lq) < 1e-6
        row = {"grid": list(mask.shape), "walkable_cells": int(mask.sum()), "pairs": pairs,
               "mcp_ms_per_path": round(1000 * ours_s / pairs, 2),
               "networkx_astar_ms_per_path": round(1000 * theirs_s / pairs, 2),
               "networkx_graph_build_s": round(graph_s, 3),
               "speedup": round(theirs_s / max(ours_s, 1e-9), 1),
               "mcp_mean_length_m": round(ours_m / pairs, 3), "astar_mean_length_m": round(theirs_m / pairs, 3),
               "same_length_share": round(same / pairs, 3)}
        work = tmp / f"place-{name}"
        if name in scripted.ACTIVITIES:
            if not (work / "placement.json").exists():
                areas.run(work, areas.AreasConfig(), Context(force=True, options={"scene": scene_dir}))
                io.write_json(work / "activity.json", scripted.activity(name), "activity")
                place.run(work, place.PlaceConfig(), Context(seed=0, force=True))
            t = time.perf_counter()
            animate.run(work, cfg, Context(force=True))
            stage_s = time.perf_counter() - t
            phases = Workdir(work).ledger.entry("animate")["details"]["phases"]
            doc = io.read_json(work / "animation.json", "animation")
            row.update({"characters": len(doc["characters"]), "keyframes": len(doc["keyframes"]),
                        "stage_s": round(stage_s, 3), "phases_s": phases, "duration_s": doc["duration"],
                        "walks": doc["stats"]["walks"], "walked_m": doc["stats"]["walked_m"],
                        "video_frames": (doc["video"] or {}).get("frames"),
                        "glb_mb": round((work / "animation.glb").stat().st_size / 1e6, 2)})
        out[name] = row
        _log(f"animate {name}: {row}")
    return out


def bench_run(root: Path, fixtures: list[str], tmp: Path) -> dict:
    """`vgact run` end to end per fixture (built-in reasoner), in a fresh process each: wall time,
    each stage's share of it, and the process's peak resident memory."""
    import subprocess

    code = ("import resource, sys, time; from pathlib import Path; from vgact import pipeline; "
            "t = time.perf_counter(); pipeline.run(Path(sys.argv[1]), Path(sys.argv[2]), pipeline.Options(seed=0), "
            "log=lambda m: None); print(time.perf_counter() - t, "
            "resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)")
    out = {}
    for name in fixtures:
        scene = root / "fixtures" / name
        if not (scene / "scene.json").exists():
            continue
        work = tmp / f"run-{name}"
        res = subprocess.run([sys.executable, "-c", code, str(scene), str(work)], capture_output=True, text=True)
        if res.returncode != 0:
            out[name] = {"error": res.stderr.strip().splitlines()[-1:]}
            continue
        wall, rss_kb = res.stdout.split()[-2:]
        timings = {s: e["wall_s"] for s, e in Workdir(work).ledger.entries().items()}
        total = sum(timings.values())
        act = io.read_json(work / "activity.json")
        out[name] = {
            "wall_s": round(float(wall), 2),
            "peak_rss_mb": round(int(rss_kb) / 1024, 1),
            "characters": len(act["characters"]),
            "keyframes": len(act["keyframes"]),
            "stage_s": timings,
            "stage_share": {k: round(v / total, 3) for k, v in timings.items()},
        }
        _log(f"run {name}: {out[name]}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--fixtures", default=",".join(FIXTURES))
    ap.add_argument("--only", default="", help="comma-separated sections to run (views, place, activity, animate, run); default: all")
    args = ap.parse_args(argv)
    root = Path(__file__).resolve().parents[1]
    fixtures = [f for f in args.fixtures.split(",") if f]
    results = {"vgact_version": __version__, "machine": {"python": platform.python_version(),
               "cpu": platform.processor() or platform.machine()}}
    with tempfile.TemporaryDirectory(prefix="vgact-bench-") as tmp:
        only = {x for x in args.only.split(",") if x}
        if not only or "views" in only:
            results["views"] = bench_views(root, fixtures, Path(tmp))
        if not only or "place" in only:
            results["place"] = bench_place(root, fixtures, Path(tmp))
        if not only or "activity" in only:
            results["activity"] = bench_activity(root, fixtures, Path(tmp))
        if not only or "animate" in only:
            results["animate"] = bench_animate(root, fixtures, Path(tmp))
        if not only or "run" in only:
            results["run"] = bench_run(root, fixtures, Path(tmp))
    io.write_json(args.out, results)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
