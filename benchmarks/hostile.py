"""Bad input is refused quickly and small: time and peak memory of each refusal (issue 15).

Runs the command line on each reproducer of ``tests/data/hostile/`` (and on
generated files: a 50 MB scene of 2.5 million points, the same with a
comment every 1,000 points, 50 MB of points written as mappings, a .plan
nested 100,000 levels deep) in a fresh process under ``/usr/bin/time``, and
reports the exit status, wall and CPU seconds, peak resident memory and
the first line of stderr. The target: every refusal exit 2 within 2 s and
200 MB (on an idle machine; the interpreter and imports alone take about
0.5 s and 90 MB, so that is included).

Usage: ``python benchmarks/hostile.py``. Prints a table and writes
``benchmarks/results/hostile.csv``.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
H = ROOT / "tests" / "data" / "hostile"
FIELDS = ("case", "exit", "wall_s", "cpu_s", "peak_mb", "first_line")


def _big(path: Path, row: str, every: int = 0) -> Path:
    """A 50 MB scene of points written as ``row``; with ``every``, a comment line after each ``every`` rows."""
    with path.open("w") as f:
        f.write("missionplan: 1\nstart: [0, 0, 0]\ninspection_points:\n")
        n = 50_000_000 // len(row)
        if every:
            f.write((row * every + "  # a comment\n") * (n // every))
        else:
            f.write(row * n)
    return path


def _cases(tmp: Path) -> list[tuple[str, list[str]]]:
    big = _big(tmp / "D8_50MB.yaml", "  - [12.345678, 23.456789, 4.5678]\n")
    # The same with a comment every 1,000 points (the byte count skips comment lines, as the parser does).
    commented = _big(tmp / "D8_commented.yaml", "  - [12.345678, 23.456789, 4.5678]\n", every=1000)
    mappings = _big(tmp / "D8_mappings.yaml", "  - {position: [12.345678, 23.456789, 4.5678], name: p}\n")
    deep = tmp / "D4_deep.plan"
    deep.write_text('{"fileType": "Plan", "x": ' + "[" * 100_000 + "]" * 100_000 + "}")
    out = str(tmp / "x.plan")
    build = [(f"build {n}", ["build", str(H / n), "-o", out]) for n in (
        "D3_bigint_start.yaml", "D4_deep_nesting.yaml", "D5_billion_laughs.yaml", "D6_far_coordinates_5e6.yaml",
        "D6_far_coordinates_1e12.yaml", "D12_hold_time_1e308.yaml", "D15_octal_0300.yaml",
        "D2_no_ground_point_below_start.yaml")]
    build.append(("build D8 (50 MB, 2.5 M points)", ["build", str(big), "-o", out]))
    build.append(("build D8 commented", ["build", str(commented), "-o", out]))
    build.append(("build D8 as 0.9 M mappings", ["build", str(mappings), "-o", out]))
    check = [(f"check {n}", ["check", str(H / n), "--scene", str(H / "base.yaml")]) for n in (
        "D3_bigint_param.plan", "D8_lat1000.plan", "D10_nan_home.plan", "D11_nan_altitude.plan",
        "D11_inf_altitude.plan")]
    check.append(("check D4 (.plan 100,000 deep)", ["check", str(deep), "--scene", str(H / "base.yaml")]))
    fly = [(f"fly --sitl {n}", ["fly", str(H / n), "--sitl", "--scene", str(H / "base.yaml")]) for n in (
        "D8_lat1000.plan", "D11_nan_altitude.plan")]
    usage = [("build --seed -1", ["build", str(H / "base.yaml"), "--seed", "-1"]), ("fly FOLDER", ["fly", str(H)])]
    return build + check + fly + usage


def _run(args: list[str]) -> dict:
    proc = subprocess.run(["/usr/bin/time", "-f", "%e %U %S %M", sys.executable, "-m", "missionplan", *args],
                          capture_output=True, text=True, cwd=ROOT)
    *err, stats = proc.stderr.strip().splitlines()
    wall, user, sys_, rss = stats.split()
    first = next((ln for ln in err if ln.strip() and not ln.startswith("Command exited")), "")
    code = proc.returncode
    return {"exit": code, "wall_s": float(wall), "cpu_s": round(float(user) + float(sys_), 2),
            "peak_mb": round(int(rss) / 1024, 1), "first_line": first[:110]}


def main() -> None:
    load = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for name, args in _cases(Path(d)):
            rows.append({"case": name, **_run(args)})
    out = ROOT / "benchmarks" / "results" / "hostile.csv"
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        w.writerows(rows)
    print(f"{'case':<42} {'exit':>4} {'wall s':>7} {'cpu s':>6} {'peak MB':>8}  first line")
    for r in rows:
        print(f"{r['case']:<42} {r['exit']:>4} {r['wall_s']:>7.2f} {r['cpu_s']:>6.2f} {r['peak_mb']:>8.1f}  "
              f"{r['first_line'][:70]}")
    bad = [r for r in rows if r["exit"] != 2 or r["cpu_s"] > 2.0 or r["peak_mb"] > 200]
    print(f"{len(rows) - len(bad)} of {len(rows)} refused with exit 2 within 2 s CPU and 200 MB; wrote {out}")
    print(f"load average (1 min) {load:.2f} before, {os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
