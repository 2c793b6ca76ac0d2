"""Where the kernel's time goes: a sampling profile of the render threads, per compiled function.

    .venv/bin/python benchmarks/profile_kernel.py SCENE [--res 320 240] [--spp 4] [--renders 4]
                                                  [--threads 1] [--top 20]

perf (Linux `perf`, the software cpu-clock event, so it works in a VM without hardware counters)
samples the threads named `whitted-tiles` (`tracer.render.run_kernel` names them) while the scene
renders `--renders` times. Numba's compiled code has no symbols perf can see, so this writes perf's
map of JIT code, /tmp/perf-<pid>.map: every function of the kernel's compiled object (its ELF
symbol table gives names and sizes, the loaded library their addresses). A kernel loaded from the
on-disk cache keeps no object to read, so the run compiles into a fresh, temporary cache (about
30-60 s) before it profiles. Functions marked inline="always" are part of their callers' rows.

Prints the machine and a markdown table: function, share of the render threads' samples.
`--annotate NAME` (a function's short name, e.g. tracer.kernel.trace_sample) also prints its
hottest instructions: the samples' offsets into the function, matched to objdump's disassembly of
the compiled object, each with the instructions before it (where a call's arguments are set up).
"""

from __future__ import annotations

import argparse
import bisect
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

_CACHE = tempfile.mkdtemp(prefix="whitted-profile-")
os.environ["NUMBA_CACHE_DIR"] = _CACHE        # before numba and tracer read it: compile, keep the object

import numba  # noqa: E402  (before colour-science, the project's rule)

_STT_FUNC, _SHT_SYMTAB = 2, 2


def elf_functions(obj: bytes) -> list[tuple[str, int]]:
    """(name, size) of every sized function symbol of an ELF64 little-endian object file."""
    if obj[:4] != b"\x7fELF" or obj[4] != 2 or obj[5] != 1:
        raise ValueError("not an ELF64 little-endian object")
    shoff = struct.unpack_from("<Q", obj, 0x28)[0]
    shentsize, shnum = struct.unpack_from("<HH", obj, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", obj, shoff + i * shentsize) for i in range(shnum)]
    out = []
    for sec in sections:
        if sec[1] != _SHT_SYMTAB:
            continue
        strings = sections[sec[6]][4]            # the linked string table's file offset
        for k in range(sec[5] // 24):
            name, info, _, _, _, size = struct.unpack_from("<IBBHQQ", obj, sec[4] + 24 * k)
            if info & 0xF == _STT_FUNC and size > 0:
                start = strings + name
                out.append((obj[start:obj.index(b"\0", start)].decode(), size))
    return out


def write_perf_map(dispatchers) -> tuple[Path, dict]:
    """/tmp/perf-<pid>.map for every compiled overload of `dispatchers` (freshly compiled ones), and
    {address: (size, symbol, compiled object bytes)} for `annotate` (a function linked into several
    libraries has several addresses)."""
    rows = {}
    for disp in dispatchers:
        for cres in disp.overloads.values():
            lib = cres.library
            obj = lib._get_compiled_object()
            for name, size in elf_functions(obj):
                addr = lib.get_pointer_to_function(name)
                if addr:
                    rows[addr] = (size, name, obj)
    path = Path(f"/tmp/perf-{os.getpid()}.map")
    path.write_text("".join(f"{a:x} {s:x} {n}\n" for a, (s, n, _) in sorted(rows.items())))
    return path, rows


def annotate(data: Path, rows: dict, short: str, top: int, context: int = 6) -> str:
    """The hottest instructions of the function named `short`: perf's sampled addresses in its most
    sampled copy, matched to objdump's disassembly of that copy's compiled object."""
    copies = {a: r for a, r in rows.items() if short_name(r[1]) == short}
    if not copies:
        return f"\nno compiled function named {short}"
    rep = subprocess.run(["perf", "script", "-i", str(data), "--comms", "whitted-tiles", "-F", "ip"],
                         capture_output=True, text=True, check=True)
    offsets = {a: Counter() for a in copies}
    for line in rep.stdout.split():
        ip = int(line, 16)
        for a, (size, _, _) in copies.items():
            if a <= ip < a + size:
                offsets[a][ip - a] += 1
    addr = max(offsets, key=lambda a: sum(offsets[a].values()))
    size, sym, obj = copies[addr]
    with tempfile.NamedTemporaryFile(suffix=".o") as f:
        f.write(obj)
        f.flush()
        dis = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-M", "intel", f"--disassemble={sym}",
                              f.name], capture_output=True, text=True, check=True).stdout
    lines = [m for m in (re.match(r"\s*([0-9a-f]+):\s*(.*)", ln) for ln in dis.splitlines()) if m]
    base = int(lines[0].group(1), 16) if lines else 0
    starts = [int(m.group(1), 16) - base for m in lines]
    hits = Counter()          # a sample inside an instruction counts for that instruction
    for off, n in offsets[addr].items():
        k = bisect.bisect_right(starts, off) - 1
        hits[starts[k] if k >= 0 else off] += n
    index = {off: k for k, off in enumerate(starts)}
    total = sum(hits.values())
    out = [f"\n## {short}: {total} samples in its most sampled copy (of {len(copies)}), {len(lines)} "
           f"instructions; hottest {top}\n"]
    for off, n in hits.most_common(top):
        k = index.get(off)
        out.append(f"--- +0x{off:x}: {n} samples ({100.0 * n / max(total, 1):.1f} %)")
        if k is not None:
            out.extend(f"    {m.group(1)}: {m.group(2)}" for m in lines[max(0, k - context):k + 1])
    return "\n".join(out)


def short_name(symbol: str) -> str:
    """tracer.shade.area_light from Numba's mangled _ZN6tracer5shade10area_lightB4v193B56...E..."""
    if not symbol.startswith("_ZN"):
        return symbol
    parts, i = [], 3
    while i < len(symbol) and symbol[i].isdigit():
        m = re.match(r"\d+", symbol[i:])
        n = int(m.group())
        i += len(m.group())
        parts.append(symbol[i:i + n])
        i += n
    return ".".join(parts) or symbol


def profile(data: Path, seconds_fn) -> Counter:
    """Run seconds_fn() under `perf record` attached to this process, into `data`; samples per
    symbol of the render threads."""
    rec = subprocess.Popen(["perf", "record", "-e", "cpu-clock", "-F", "2999", "-p", str(os.getpid()),
                            "-o", str(data)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(1.0)                        # perf attaches
    try:
        seconds_fn()
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=60)
    rep = subprocess.run(["perf", "report", "-i", str(data), "--comms", "whitted-tiles", "--sort", "symbol",
                          "--stdio", "--no-children", "-F", "sample,symbol"],
                         capture_output=True, text=True, check=True)
    counts = Counter()
    for line in rep.stdout.splitlines():
        m = re.match(r"\s*(\d+)\s+\[\.\]\s+(\S+)", line)
        if m:
            counts[short_name(m.group(2))] += int(m.group(1))
    return counts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--res", type=int, nargs=2, default=(320, 240))
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--renders", type=int, default=4)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--top", type=int, default=20)
    ap.add_argument("--annotate", metavar="NAME", help="also print this function's hottest instructions")
    a = ap.parse_args()
    if shutil.which("perf") is None:
        print("perf is not installed (Debian: linux-perf)", file=sys.stderr)
        return 2
    from ci.regress import machine
    from tracer import kernel
    from tracer.render import render
    from usd_io import load_scene
    scene = load_scene(a.scene, width=a.res[0], height=a.res[1], spp=a.spp).scene
    numba.set_num_threads(a.threads)
    t0 = time.perf_counter()
    first = render(scene)
    print(f"machine: {machine()}\ncompiled in a fresh cache: {time.perf_counter() - t0:.1f} s; "
          f"effects {', '.join(first.effects.active) or 'none'}")
    perf_map, rows = write_perf_map([kernel.render_tiles])
    traces = []
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        counts = profile(data, lambda: traces.extend(render(scene).stats.trace_seconds
                                                     for _ in range(a.renders)))
        hottest = annotate(data, rows, a.annotate, a.top) if a.annotate else ""
    perf_map.unlink(missing_ok=True)
    shutil.rmtree(_CACHE, ignore_errors=True)
    total = sum(counts.values())
    print(f"{a.scene} {a.res[0]}x{a.res[1]}, {a.spp} spp, {a.threads} thread(s): trace "
          f"{min(traces):.3f}-{max(traces):.3f} s a render, {first.stats.rays:,} rays, {total} samples\n")
    print("| function | share of the render threads' samples |\n|---|---|")
    for name, n in counts.most_common(a.top):
        print(f"| `{name}` | {100.0 * n / total:.1f} % |")
    print(hottest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
