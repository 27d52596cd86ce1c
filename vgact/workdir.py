"""The work directory: one object that names every artifact path, and stage provenance."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from . import __version__, io
from .errors import BadInput, MissingArtifact

# Which command writes each artifact, for "run '...' first" messages.
_PRODUCER = {
    "scene.json": "vgact areas SCENE -o {work}",
    "areas.json": "vgact areas SCENE -o {work}",
    "views.json": "vgact render-views {work}",
    "scene_graph.json": "vgact scene-graph {work}",
    "activity.json": "vgact activity {work}",
    "constraints.json": "vgact place {work}",
    "placement.json": "vgact place {work}",
    "animation.json": "vgact animate {work}",
    "report.json": "vgact evaluate {work}",
}


@dataclass(frozen=True)
class Workdir:
    """Every path of a run's work directory (see DESIGN.md, "Artifacts")."""

    root: Path

    def __post_init__(self):
        object.__setattr__(self, "root", Path(self.root))

    # artifacts
    @property
    def scene_json(self) -> Path:
        return self.root / "scene.json"

    @property
    def areas_json(self) -> Path:
        return self.root / "areas.json"

    @property
    def views_json(self) -> Path:
        return self.root / "views.json"

    @property
    def views_dir(self) -> Path:
        return self.root / "views"

    def view_png(self, index: int, kind: str) -> Path:
        """``views/rgb_007.png``, ``views/seg_007.png`` (16-bit ids), ``views/som_007.png``, ``views/depth_007.png``."""
        if kind not in ("rgb", "seg", "som", "depth"):
            raise ValueError(f"unknown view image kind {kind!r}")
        return self.views_dir / f"{kind}_{index:03d}.png"

    @property
    def scene_graph_json(self) -> Path:
        return self.root / "scene_graph.json"

    @property
    def activity_json(self) -> Path:
        return self.root / "activity.json"

    @property
    def constraints_json(self) -> Path:
        return self.root / "constraints.json"

    @property
    def placement_json(self) -> Path:
        return self.root / "placement.json"

    @property
    def plans_dir(self) -> Path:
        return self.root / "plans"

    def plan_png(self, keyframe: int) -> Path:
        return self.plans_dir / f"keyframe_{keyframe:02d}.png"

    @property
    def animation_json(self) -> Path:
        return self.root / "animation.json"

    @property
    def frames_dir(self) -> Path:
        return self.root / "frames"

    def frame_png(self, keyframe: int) -> Path:
        return self.frames_dir / f"keyframe_{keyframe:02d}.png"

    @property
    def preview_mp4(self) -> Path:
        return self.root / "preview.mp4"

    @property
    def animation_glb(self) -> Path:
        return self.root / "animation.glb"

    @property
    def report_json(self) -> Path:
        return self.root / "report.json"

    @property
    def llm_dir(self) -> Path:
        return self.root / "llm"

    def stage_config(self, stage: str) -> Path:
        """``<stage>.config.json``: resolved config, version, seed and input/output hashes."""
        return self.root / f"{stage}.config.json"

    # reading with checks
    def require(self, path: Path) -> Path:
        """Return ``path`` if it exists, else raise MissingArtifact naming the command to run."""
        if not path.exists():
            if not self.root.is_dir():
                raise BadInput(f"{self.root}: work dir not found — run 'vgact areas SCENE -o {self.root}' first")
            cmd = _PRODUCER.get(path.name, "the previous stage").format(work=self.root)
            raise MissingArtifact(path, cmd)
        return path

    def read(self, path: Path, schema: str):
        """Read and validate an artifact that must exist (unless its bytes are what its stage wrote
        and recorded: they were validated then); warn if its inputs changed since."""
        data = io.read_json(self.require(path), schema, trusted=self.recorded_digest(path))
        for line in self.stale_inputs(path):
            print(f"warning: {line}", file=sys.stderr)
        return data

    def _provenance_for(self, artifact: Path) -> Path | None:
        for cfg in sorted(self.root.glob("*.config.json")):
            try:
                rec = io.load_json(cfg)
            except BadInput:
                continue
            if isinstance(rec, dict) and artifact.name in rec.get("outputs", {}):
                return cfg
        return None

    def recorded_digest(self, artifact: Path) -> str | None:
        """The sha256 that the stage which wrote ``artifact`` recorded for it (this vgact version only)."""
        cfg = self._provenance_for(artifact)
        if cfg is None:
            return None
        rec = io.load_json(cfg)
        if rec.get("vgact_version") != __version__:
            return None
        digest = rec.get("outputs", {}).get(self.rel(artifact))
        return digest if isinstance(digest, str) else None

    def stale_inputs(self, artifact: Path) -> list[str]:
        """Lines naming each input of ``artifact`` that changed since the artifact was made."""
        cfg = self._provenance_for(artifact)
        if cfg is None:
            return []
        rec = io.load_json(cfg)
        out = []
        for rel, digest in rec.get("inputs", {}).items():
            p = self.root / rel
            if not p.exists():
                out.append(f"{artifact.name} was made from {rel}, which is gone — rerun '{rec['stage']}'")
            elif io.sha256_file(p) != digest:
                out.append(f"{artifact.name} is older than {rel} (changed since) — rerun 'vgact {rec['stage']} {self.root}'")
        return out

    def edited_outputs(self, stage: str) -> list[str]:
        """Outputs of ``stage`` whose bytes differ from what the stage wrote (hand-edited)."""
        cfg = self.stage_config(stage)
        if not cfg.exists():
            return []
        rec = io.read_json(cfg, "stage_config")
        return [rel for rel, digest in rec["outputs"].items()
                if (self.root / rel).exists() and io.sha256_file(self.root / rel) != digest]

    def recorded_run_holds(self, stage: str) -> bool:
        """True when ``stage``'s record exists (this version), its recorded inputs still have the
        recorded hashes, and its outputs exist: what it made still follows from what it read."""
        cfg = self.stage_config(stage)
        if not cfg.exists():
            return False
        try:
            rec = io.read_json(cfg, "stage_config")
        except BadInput:
            return False
        if rec["vgact_version"] != __version__:
            return False
        for rel, digest in rec["inputs"].items():
            p = self.root / rel
            if not p.exists() or io.sha256_file(p) != digest:
                return False
        return all((self.root / rel).exists() for rel in rec["outputs"])

    def rel(self, p: Path) -> str:
        p = Path(p)
        try:
            return p.resolve().relative_to(self.root.resolve()).as_posix()
        except ValueError:
            return p.resolve().as_posix()

    def record(self, stage: str, config: dict, seed: int | None, inputs: list[Path], outputs: list[Path]) -> Path:
        """Write ``<stage>.config.json`` beside the artifacts just written."""
        rec = {
            "schema": "vgact.stage_config/1",
            "stage": stage,
            "vgact_version": __version__,
            "seed": seed,
            "config": config,
            "inputs": {self.rel(p): io.sha256_file(p) for p in inputs},
            "outputs": {self.rel(p): io.sha256_file(p) for p in outputs},
        }
        return io.write_json(self.stage_config(stage), rec, "stage_config")

    def guard_edits(self, stage: str, force: bool) -> None:
        """Refuse to overwrite outputs of ``stage`` edited by hand, unless ``force``."""
        edited = self.edited_outputs(stage)
        if edited and not force:
            raise BadInput(f"{self.root / edited[0]} was edited by hand since vgact wrote it — "
                           f"pass --force to overwrite it, or keep it and run the next stage")
