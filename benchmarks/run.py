"""The mavsim performance harness (issue 7, docs/model.md 6): ``make bench`` / ``--quick``.

Runs every benchmark item in one process (children where peak memory must be isolated),
prints a table of the ratios measured in this run beside their targets, and writes
``benchmarks/RESULTS.md`` with the machine description. Numbers depend on the machine
and on what else runs on it: the load average before and after is recorded.

Items: 1 DES overhead over raw SimPy; 2 fast vs des (paper); 3 the carleton tour vs the
original Java MAVSIM (time per round, peak memory); 4 the full paper sweep; 5 scaling with
m and map size; 6 city scale (swarms of 10,000, 150 x 150 grids, prepare and the OSM
pipeline of a 100,000-node city); P the DES profile; S bulk seeding, public against
ctypes; and the sweep ``bench_batch`` module when present.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib
import os
import platform
import subprocess
import sys
import time
import traceback
from importlib import metadata
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_util import REPO, Ratio, Section

ITEMS: dict[str, str] = {
    "engine": "bench_engine",  # items 1, 2
    "carleton": "bench_carleton",  # item 3
    "sweep": "bench_sweep",  # item 4
    "scaling": "bench_scaling",  # item 5
    "city": "bench_city",  # item 6: big swarms, big grids, prepare and OSM at city size
    "profile": "bench_profile",
    "seeding": "bench_seeding",  # item S: the ctypes seeding path against the public one
    "batch": "bench_batch",  # when present
}

PACKAGES = (
    "mavsim",
    "numpy",
    "scipy",
    "simpy",
    "networkx",
    "osmnx",
    "pandas",
    "pyarrow",
    "dask",
    "pyyaml",
)


# ------------------------------------------------------------------ machine
def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _ram_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) / 1024**2
    except OSError:
        pass
    return None


def _version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return "-"


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=False,
            timeout=10,
        )
        return out.stdout.strip() or "-"
    except (OSError, subprocess.SubprocessError):
        return "-"


def machine() -> dict[str, Any]:
    ram = _ram_gb()
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "ram_gb": f"{ram:.1f}" if ram else "-",
        "os": platform.platform(),
        "python": platform.python_version(),
        "packages": {p: _version(p) for p in PACKAGES},
        "commit": _git_commit(),
        "load_avg": _loadavg(),
    }


def _loadavg() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "-"


# ------------------------------------------------------------------ rendering
def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def md_table(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    cols: list[str] = []
    for r in rows:
        cols += [c for c in r if c not in cols]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(_cell(r.get(c, "")) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def _ratio_row(r: Ratio) -> dict[str, Any]:
    met = r.met
    if r.target is None:
        target, verdict = "-", "-"
    else:
        target = f"{'>=' if r.higher_is_better else '<='} {r.target:g} {r.unit}"
        if met:
            verdict = "met"
        else:
            factor = r.target / r.value if r.higher_is_better else r.value / r.target
            verdict = f"MISSED by {factor:.2f}x"
    return {
        "item": r.item,
        "measure": r.name,
        "value": f"{r.value:.4g} {r.unit}",
        "target": target,
        "verdict": verdict,
    }


def _as_sections(obj: Any, item: str) -> list[Section]:
    """Accept what a benchmark module's ``run(quick)`` returns: sections, dicts or text."""
    if isinstance(obj, Section):
        return [obj]
    if isinstance(obj, list | tuple):
        out: list[Section] = []
        for o in obj:
            out += _as_sections(o, item)
        return out
    sec = Section(item, f"{item} (external benchmark)")
    if isinstance(obj, dict):
        sec.title = str(obj.get("title", sec.title))
        rows = obj.get("rows")
        if isinstance(rows, list):
            sec.rows = [dict(r) for r in rows]
        sec.notes += [str(n) for n in obj.get("notes", [])]
        if not sec.rows:
            sec.rows = [{k: v for k, v in obj.items() if k not in ("title", "notes")}]
    elif obj is not None:
        sec.notes.append(str(obj))
    return [sec]


def render(
    sections: list[Section], info: dict[str, Any], args: argparse.Namespace, wall_s: float
) -> str:
    ratios = [r for s in sections for r in s.ratios]
    pk = ", ".join(f"{k} {v}" for k, v in info["packages"].items())
    out = [
        "# mavsim benchmarks",
        "",
        f"Written by `python benchmarks/run.py{' --quick' if args.quick else ''}` on "
        f"{dt.datetime.now(dt.UTC).strftime('%Y-%m-%d %H:%M UTC')} (commit {info['commit']}), "
        f"in {wall_s:.0f} s.",
        "",
        "## Machine",
        "",
        f"- CPU: {info['cpu']}, {info['cores']} logical cores; RAM {info['ram_gb']} GB",
        f"- OS: {info['os']}; Python {info['python']}",
        f"- Packages: {pk}",
        f"- Load average (1, 5, 15 min) before: {info['load_avg']}; after: {_loadavg()}. "
        "A load above 0 means other work shared the cores during the run: the timings "
        "are then pessimistic and noisy (numbers taken while others work on the same "
        "machine are; rerun `make bench` on an idle machine for reference values).",
        "",
        "## Ratios measured in this run",
        "",
        md_table([_ratio_row(r) for r in ratios]),
        "",
    ]
    for s in sections:
        out += [f"## {s.item}. {s.title}", ""]
        if s.skipped:
            out += [f"Skipped: {s.skipped}.", ""]
            continue
        if s.rows:
            out += [md_table(s.rows), ""]
        out += [f"- {n}" for n in s.notes]
        if s.notes:
            out.append("")
    return "\n".join(out)


# ------------------------------------------------------------------ main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer replications (~3 minutes)")
    ap.add_argument("--only", nargs="+", choices=list(ITEMS), help="run these items only")
    ap.add_argument(
        "--out",
        type=Path,
        default=REPO / "benchmarks" / "RESULTS.md",
        help="where to write the results (default benchmarks/RESULTS.md)",
    )
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args(argv)
    info = machine()
    t0 = time.perf_counter()
    sections: list[Section] = []
    failed = False
    for key in args.only or list(ITEMS):
        name = ITEMS[key]
        if not (Path(__file__).resolve().parent / f"{name}.py").is_file():
            if key != "batch":
                sections.append(Section(key, name, skipped=f"{name}.py is missing"))
            continue
        print(f"[bench] {key} ...", file=sys.stderr, flush=True)
        t = time.perf_counter()
        try:
            module = importlib.import_module(name)
            sections += _as_sections(module.run(args.quick), key)
        except Exception as exc:  # report and go on: one broken item must not hide the rest
            failed = True
            traceback.print_exc()
            sections.append(Section(key, name, skipped=f"failed: {type(exc).__name__}: {exc}"))
        print(f"[bench] {key} done in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    text = render(sections, info, args, wall)
    ratios = [r for s in sections for r in s.ratios]
    print(md_table([_ratio_row(r) for r in ratios]))
    if not args.no_write:
        args.out.write_text(text + "\n")
        print(f"\nwrote {args.out}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
