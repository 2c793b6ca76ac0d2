"""A long fuzzing campaign over generated USD stages (tests/bad_input/stagegen.py).

    python benchmarks/fuzz.py --minutes 30 [--out fuzz-findings] [--no-povray] [--seed N] [--atheris]

Every stage runs through load, render at 16x12, EXR write, SDL export and a POV-Ray parse
(tests/bad_input/fuzzrun.py states the property). Each finding, the first time its signature is
seen, is written to --out as NNN.usda (the stage, a reproducer: `whitted render NNN.usda -o x.exr`)
and NNN.txt (one line: what happened); the campaign ends with a count of examples, outcomes and
distinct findings. Exit 1 if anything was found. A finding becomes a test in tests/bad_input/.

A crash (USD or a kernel killing the process with a signal) cannot be caught in-process, so the
examples run in a worker process that writes each stage to --out/current.usda before running it;
when the worker dies, this supervisor keeps that stage as a finding ("crash: the process died
with SIGSEGV") and starts a new worker for the time left. A stage that runs past HANG_SECONDS is
ended the same way (SIGALRM) and kept as a "hang" finding.

--atheris (the `fuzz` extra: pip install -e .[fuzz]) draws the same stages from atheris' byte
stream instead of Hypothesis' random one (`fuzz_one_input`: the bytes are the choices the
strategies make), so the campaign is coverage-guided: libFuzzer keeps the inputs that reach new
lines or comparisons of usd_io, pov_export and the tracer's plain-Python modules (not the Numba
ones, whose bytecode Numba compiles and atheris' probes would break) in --out/corpus, which the
next campaign starts from. libFuzzer's signal handlers are off, so a crash ends the worker as
above; its timer ends a hang (exit ATHERIS_HANG) and an escaped exception ends the worker with
ATHERIS_ERROR, both kept as findings the same way. Its status lines go to stderr.
"""

from __future__ import annotations

import argparse
import collections
import importlib
import json
import pkgutil
import random
import signal
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "bad_input")]


#: Seconds one stage may take (load, render, POV-Ray) before the worker is taken to hang.
HANG_SECONDS = 120
#: Exit codes of an atheris worker that libFuzzer ended: a stage past HANG_SECONDS (its own timer,
#: which owns SIGALRM there), an exception that escaped the property.
ATHERIS_HANG, ATHERIS_ERROR = 70, 71


class _TimeUp(BaseException):
    """Ends the campaign from inside Hypothesis (a BaseException, so it is not taken for a failure)."""


def supervise(minutes: float, out: Path, povray: bool, seed: int, engine: str = "hypothesis") -> int:
    """Run workers until the time is up; a worker killed by a signal leaves its stage as a crash finding
    (an atheris worker also when it ends with an error code: libFuzzer's, for an exception it caught)."""
    import subprocess
    out.mkdir(parents=True, exist_ok=True)
    (out / Tally.COUNTS).unlink(missing_ok=True)   # this campaign's counts (findings of earlier ones stay)
    deadline, found = time.monotonic() + 60.0 * minutes, 0
    while (left := deadline - time.monotonic()) > 1.0:
        command = [sys.executable, __file__, "--worker", "--minutes", f"{left / 60.0:.4f}", "--out", str(out)]
        command += ["--no-povray"] * (not povray) + ["--seed", str(seed)] + ["--atheris"] * (engine == "atheris")
        code = subprocess.call(command)
        if code >= 0 and (engine == "hypothesis" or code == 0):
            if engine == "atheris":   # libFuzzer ended the worker at its time limit
                (out / "current.usda").unlink(missing_ok=True)
                print(Tally.read(out), flush=True)
            return max(code, 1 if found or Tally.saved(out).get("seen") else 0)
        current = out / "current.usda"
        stem = out / f"crash-{found:03d}"
        if current.exists():
            current.rename(stem.with_suffix(".usda"))
        if code == ATHERIS_HANG:
            what = f"hang: the stage ran past {HANG_SECONDS} s"
        elif code > 0:
            what = f"crash: the atheris worker ended with exit code {code} (libFuzzer's report is above)"
        else:
            name = signal.Signals(-code).name if -code in signal.Signals._value2member_map_ else str(-code)
            what = (f"hang: the stage ran past {HANG_SECONDS} s" if -code == signal.SIGALRM
                    else f"crash: the process died with {name}")
        stem.with_suffix(".txt").write_text(what + "\n", encoding="utf-8")
        print(f"finding {stem.name}: {what}", flush=True)
        found += 1
        seed = random.getrandbits(64)   # the same seed would crash again at once
    return 1 if found else 0


class Tally:
    """One worker's examples: each stage run with the hang alarm set, outcomes counted, each new finding
    kept as NNN.usda and NNN.txt. The counts are also written to --out/counts.json after every
    example, since an atheris worker never returns (libFuzzer ends the process)."""

    COUNTS = "counts.json"

    def __init__(self, out: Path, povray: bool, alarm: bool = True):
        """Continues the counts of this campaign's earlier workers (those a crash or hang ended).
        alarm: end a stage past HANG_SECONDS with SIGALRM (off under atheris, whose timer does it)."""
        self.out, self.povray, self.alarm = out, povray, alarm
        before = self.saved(out)
        self.counts = collections.Counter({k: before.get(k, 0) for k in ("image", "error", "finding")})
        self.seen: dict[str, str] = dict(before.get("seen", {}))
        self.started = time.monotonic() - before.get("seconds", 0.0)

    def run(self, stage) -> None:
        from fuzzrun import run_stage
        from stagegen import usda

        (self.out / "current.usda").write_text(usda(stage), encoding="utf-8")
        if self.alarm:
            signal.alarm(HANG_SECONDS)   # SIGALRM's default action ends the worker even inside a kernel
        outcome = run_stage(stage, povray=self.povray)
        if self.alarm:
            signal.alarm(0)
        self.counts[outcome.kind] += 1
        if outcome.kind == "finding" and outcome.signature not in self.seen:
            stem = self.out / f"{len(list(self.out.glob('[0-9][0-9][0-9].txt'))):03d}"
            stem.with_suffix(".usda").write_text(usda(stage), encoding="utf-8")
            stem.with_suffix(".txt").write_text(outcome.detail.replace("\n", " | ") + "\n", encoding="utf-8")
            self.seen[outcome.signature] = stem.name
            print(f"finding {stem.name}: {outcome.detail.splitlines()[0][:200]}", flush=True)
        (self.out / self.COUNTS).write_text(json.dumps({**self.counts, "seen": self.seen,
                                                        "seconds": time.monotonic() - self.started}))

    def summary(self) -> str:
        return self.line(dict(self.counts), len(self.seen), time.monotonic() - self.started, self.out)

    @staticmethod
    def line(counts: dict, distinct: int, seconds: float, out: Path) -> str:
        total = sum(counts.get(k, 0) for k in ("image", "error", "finding"))
        return (f"{total} stages in {seconds:.0f}s: {counts.get('image', 0)} rendered, {counts.get('error', 0)} "
                f"refused with a project error, {counts.get('finding', 0)} findings ({distinct} distinct) -> {out}")

    @classmethod
    def saved(cls, out: Path) -> dict:
        """The counts file of this campaign's workers ({} before the first stage)."""
        path = out / cls.COUNTS
        return json.loads(path.read_text()) if path.exists() else {}

    @classmethod
    def read(cls, out: Path) -> str:
        """The campaign's summary line, from its workers' counts file."""
        c = cls.saved(out)
        return cls.line(c, len(c.get("seen", {})), c.get("seconds", 0.0), out)


def campaign(minutes: float, out: Path, povray: bool, seed: int) -> int:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import seed as hypothesis_seed

    from stagegen import stages

    out.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + 60.0 * minutes
    tally = Tally(out, povray)

    @settings(max_examples=10 ** 9, deadline=None, database=None, suppress_health_check=list(HealthCheck),
              phases=["generate"])
    @given(stages())
    def one(stage):
        if time.monotonic() > deadline:
            raise _TimeUp
        tally.run(stage)

    one = hypothesis_seed(seed)(one)   # always seeded: the campaign is reproducible from its first line
    print(f"fuzz campaign: seed {seed}, {minutes:g} minutes, reproducers in {out}", flush=True)
    try:
        one()
    except _TimeUp:
        pass
    (out / "current.usda").unlink(missing_ok=True)
    print(tally.summary())
    return 1 if tally.seen else 0


def _instrumented() -> tuple[list[str], list[str]]:
    """(include, exclude) for atheris: the project's packages the stages reach, less every tracer module
    that uses Numba (its compiled functions' bytecode must stay as Python wrote it)."""
    exclude = [f"tracer.{p.stem}" for p in sorted((ROOT / "tracer").glob("*.py"))
               if p.stem != "__init__" and "numba" in p.read_text(encoding="utf-8")]
    return ["usd_io", "pov_export", "tracer"], exclude


def atheris_campaign(minutes: float, out: Path, povray: bool, seed: int) -> int:
    """The same stages and property, the choices drawn from atheris' coverage-guided byte stream."""
    try:
        import atheris
    except ImportError:
        print("--atheris needs atheris: pip install -e .[fuzz]", file=sys.stderr)
        return 2
    include, exclude = _instrumented()
    with atheris.instrument_imports(include=include, exclude=exclude):
        for package in include:
            pkg = importlib.import_module(package)
            for info in pkgutil.walk_packages(pkg.__path__, f"{package}."):
                if info.name not in exclude:
                    importlib.import_module(info.name)
    from hypothesis import HealthCheck, given, settings

    from stagegen import stages

    corpus = out / "corpus"
    corpus.mkdir(parents=True, exist_ok=True)
    tally = Tally(out, povray, alarm=False)

    @settings(deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(stages())
    def one(stage):
        tally.run(stage)

    print(f"fuzz campaign (atheris): seed {seed % 2 ** 31 + 1}, {minutes:g} minutes, corpus {corpus}, "
          f"reproducers in {out}", flush=True)
    argv = [sys.argv[0], str(corpus), f"-max_total_time={max(int(60 * minutes), 1)}", f"-seed={seed % 2 ** 31 + 1}",
            f"-timeout={HANG_SECONDS}", f"-timeout_exitcode={ATHERIS_HANG}", f"-error_exitcode={ATHERIS_ERROR}",
            "-rss_limit_mb=0", "-max_len=8192", "-len_control=0", f"-artifact_prefix={out}/",
            "-handle_segv=0", "-handle_bus=0", "-handle_abrt=0", "-handle_ill=0", "-handle_fpe=0",
            "-print_final_stats=1"]
    atheris.Setup(argv, one.hypothesis.fuzz_one_input)
    atheris.Fuzz()   # libFuzzer ends the process at -max_total_time
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, required=True, help="how long the campaign runs")
    p.add_argument("--out", type=Path, default=Path("fuzz-findings"), help="directory for reproducers")
    p.add_argument("--no-povray", action="store_true", help="skip the POV-Ray parse (faster)")
    p.add_argument("--seed", type=int, help="a fixed Hypothesis seed (default: random)")
    p.add_argument("--atheris", action="store_true",
                   help="coverage-guided: draw the stages from atheris' byte stream (the fuzz extra)")
    p.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if not args.minutes > 0:
        p.error("--minutes must be positive")
    seed = args.seed if args.seed is not None else random.getrandbits(64)
    engine = "atheris" if args.atheris else "hypothesis"
    if not args.worker:
        return supervise(args.minutes, args.out, not args.no_povray, seed, engine)
    run = atheris_campaign if args.atheris else campaign
    return run(args.minutes, args.out, not args.no_povray, seed)


if __name__ == "__main__":
    sys.exit(main())
