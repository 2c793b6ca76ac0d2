"""PASS / WARN / FAIL from comparison statistics and a tier's gates.

Cross-renderer (against POV-Ray): FAIL on mean Delta E or solid area; WARN on the
share of pixels over 10 or on the FLIP mean. Self-regression (against our own
baseline): the same shape, tighter. Any problem (NaN, a render that failed) is
a FAIL whatever the numbers. Order: FAIL > WARN > PASS.
"""

from __future__ import annotations

from dataclasses import dataclass

PASS, WARN, FAIL, MISSING = "PASS", "WARN", "FAIL", "MISSING"
_RANK = {PASS: 0, MISSING: 0, WARN: 1, FAIL: 2}

#: gate key -> (statistic, label, unit printer)
GATES = {
    "fail_mean": ("mean", "mean Delta E 2000", lambda v: f"{v:.3f}"),
    "fail_solid5": ("solid_5", "solid area over Delta E 5", lambda v: f"{100 * v:.3f} %"),
    "fail_over10": ("over_10", "pixels over Delta E 10", lambda v: f"{100 * v:.3f} %"),
    "warn_over10": ("over_10", "pixels over Delta E 10", lambda v: f"{100 * v:.3f} %"),
    "warn_flip_mean": ("flip_mean", "HDR-FLIP mean", lambda v: f"{v:.4f}"),
}


@dataclass(frozen=True)
class Verdict:
    status: str
    broken: tuple[str, ...]    # FAIL gates, as sentences with the numbers
    warned: tuple[str, ...]    # WARN gates


def worst(*statuses: str) -> str:
    return max(statuses, key=lambda s: _RANK[s]) if statuses else PASS


def judge(stats: dict, gates: dict, problems=()) -> Verdict:
    """Apply `gates` ({gate key: threshold}) to `stats` (ci.metrics statistics)."""
    broken, warned = [], []
    for key, limit in gates.items():
        stat, label, fmt = GATES[key]
        value = stats.get(stat)
        if value is None:
            continue
        if value > limit:
            text = f"{label} {fmt(value)} > {fmt(limit)} ({key})"
            (broken if key.startswith("fail_") else warned).append(text)
    broken.extend(problems)
    status = FAIL if broken else WARN if warned else PASS
    return Verdict(status=status, broken=tuple(broken), warned=tuple(warned))
