"""Golden cases: every shipped scene and the test scenes, built through the CLI.

``python -m tests.golden.cases --record`` (from the repository root) writes
``tests/golden/hashes.json``; ``tests/golden/test_golden.py`` rebuilds each case
and compares. Re-record only for a change that is meant to alter missions, and
say so in the commit message.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
HASHES = Path(__file__).with_name("hashes.json")

# name -> (scene file, scene overrides or None, output suffixes, extra CLI flags)
CASES: dict[str, tuple[str, dict | None, tuple[str, ...], tuple[str, ...]]] = {
    "bridge": ("missions/bridge.yaml", None, (".plan", ".waypoints"), ()),
    "bridge-no-refine": ("missions/bridge.yaml", None, (".plan",), ("--no-refine",)),
    "bridge-half-battery": ("missions/bridge.yaml", {"vehicle": {"max_flight_time": 340.0}}, (".plan",), ()),
    "gas-station": ("missions/gas_station.yaml", None, (".plan", ".waypoints"), ()),
    "gas-station-camera": ("missions/gas_station.yaml", {"camera": {"trigger": True, "gimbal_pitch": "auto"}}, (".plan",), ()),
    "arch-bridge": ("missions/arch_bridge.yaml", None, (".plan",), ()),
    "truss-tower": ("missions/truss_tower.yaml", None, (".plan",), ()),
    "tiny": ("tests/data/scenes/tiny.yaml", None, (".plan", ".waypoints"), ()),
    "tiny-flat": ("tests/data/scenes/tiny.yaml", None, (".plan",), ("--flat",)),
    "tiny-seed": ("tests/data/scenes/tiny.yaml", None, (".plan",), ("--seed", "3")),
    "tiny-coverage": ("tests/data/scenes/tiny.yaml", {"camera": {"hfov": 70.0, "vfov": 52.0},
                                                      "coverage": {"resolution": 0.25}}, (".plan",), ()),
}

# Report fields that are measurements of this run, not results
VOLATILE = {"timings", "outputs", "mesh_run"}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out.get(k, {}), v) if isinstance(v, dict) else v
    return out


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def run_case(name: str, workdir: Path) -> dict[str, str]:
    """Build one case with the CLI; sha256 of every file written and of the report."""
    scene_rel, over, suffixes, flags = CASES[name]
    scene = ROOT / scene_rel
    if over is not None:
        data = _merge(yaml.safe_load(scene.read_text()), over)
        scene = workdir / f"{name}.yaml"
        scene.write_text(yaml.safe_dump(data, sort_keys=False))
    out: dict[str, str] = {}
    for suffix in suffixes:
        target = workdir / f"{name}{suffix}"
        proc = subprocess.run(
            [sys.executable, "-m", "missionplan", "build", str(scene), "-o", str(target), "--json", *flags],
            capture_output=True, text=True, cwd=ROOT,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"{name}{suffix}: exit {proc.returncode}: {proc.stderr.strip()}")
        report = {k: v for k, v in json.loads(proc.stdout).items() if k not in VOLATILE}
        text = json.dumps(report, sort_keys=True).replace(str(workdir) + "/", "")  # sortie file names, not folders
        out[f"report{suffix}"] = _digest(text.encode())
        for f in sorted(workdir.glob(f"{name}*{suffix}")):
            out[f.name] = _digest(f.read_bytes())
            f.unlink()
    return out


def run_all() -> dict[str, dict[str, str]]:
    with tempfile.TemporaryDirectory() as d:
        return {name: run_case(name, Path(d)) for name in CASES}


if __name__ == "__main__":
    if "--record" not in sys.argv:
        sys.exit("usage: python -m tests.golden.cases --record")
    HASHES.write_text(json.dumps(run_all(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {HASHES}")
