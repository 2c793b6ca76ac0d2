"""The regression suite: every case of a manifest, in parallel, into one summary and report."""

from __future__ import annotations

import concurrent.futures as cf
import datetime
import multiprocessing
import os
import platform
import time
from pathlib import Path
from typing import Callable

from ci.gates import FAIL, PASS, WARN
from ci.manifest import SceneCase, load_manifest

MANIFEST = "manifest.toml"
BASELINES = "baselines"


def find_manifest(target: str | Path) -> Path:
    """The manifest for a scenes directory (or the manifest file itself)."""
    target = Path(target)
    return target / MANIFEST if target.is_dir() else target


def _worker_init(threads: int) -> None:
    import numba
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def _run(args) -> dict:
    from ci.suite import run_case
    case, report_dir, kw = args
    return run_case(case, report_dir, **kw)


def machine() -> str:
    cpu = platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def run_suite(target: str | Path, report_dir: str | Path, *, jobs: int = 1, only: list[str] | None = None,
              update_baselines: bool = False, progress: Callable[[str], None] = print,
              command: str = "") -> dict:
    """Run the manifest's cases; returns the summary (the report is the caller's to write)."""
    manifest = find_manifest(target)
    cases: list[SceneCase] = load_manifest(manifest)
    if only:
        unknown = sorted(set(only) - {c.name for c in cases})
        if unknown:
            raise ValueError(f"{manifest}: no scenes named {', '.join(unknown)}")
        cases = [c for c in cases if c.name in only]
    report_dir = Path(report_dir)
    report_dir.mkdir(parents=True, exist_ok=True)
    kw = dict(baselines=manifest.parent / BASELINES, update_baselines=update_baselines)
    cores = len(os.sched_getaffinity(0))
    jobs = max(1, min(jobs, len(cases)))
    threads = max(1, cores // jobs)
    kw["pov_threads"] = threads
    t0 = time.perf_counter()
    results = []
    progress(f"running {len(cases)} scenes from {manifest} with {jobs} job(s) of {threads} thread(s)")

    def done(entry):
        results.append(entry)
        tiers = entry["tiers"]
        cross = tiers.get("cross", {}).get("stats", {})
        extra = f" mean dE {cross['mean']:.3f}, solid5 {100 * cross['solid_5']:.3f} %" if cross else ""
        base = f" baseline {entry['baseline_update']}" if "baseline_update" in entry else ""
        progress(f"[{len(results)}/{len(cases)}] {entry['name']}: {entry['status']}{extra}{base} "
                 f"({entry['times'].get('total', 0):.1f}s)")
        for line in entry["tiers"].get("cross", {}).get("broken", []) + entry["tiers"].get("self", {}).get("broken", []):
            progress(f"    {line}")

    if jobs == 1:
        for case in cases:
            done(_run((case, report_dir, kw)))
    else:
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_worker_init, initargs=(threads,)) as pool:
            futures = [pool.submit(_run, (case, report_dir, kw)) for case in cases]
            for fut in cf.as_completed(futures):
                done(fut.result())
    order = {c.name: i for i, c in enumerate(cases)}
    results.sort(key=lambda e: order[e["name"]])
    totals = {s: sum(1 for e in results if e["status"] == s) for s in (PASS, WARN, FAIL)}
    totals["seconds"] = time.perf_counter() - t0
    from importlib.metadata import version

    from ci.povcache import povray_version
    return {
        "version": 1,
        "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "machine": machine(), "whitted_version": _safe(lambda: version("whitted")), "povray_version": _safe(povray_version),
        "command": command, "manifest": str(manifest), "totals": totals, "scenes": results,
    }


def _safe(fn) -> str:
    try:
        return fn()
    except Exception as exc:   # no povray: the cases say so; the header just says unknown
        return f"unknown ({exc})"


def exit_status(summary: dict) -> int:
    """0 when nothing failed, 1 otherwise."""
    return 1 if summary["totals"].get(FAIL, 0) else 0
