"""The scene suite's manifest (`scenes/manifest.toml`): settings, effects and gates per scene.

Every setting or gate a scene overrides must carry a one-line `reason` in the
same table; a manifest without one is refused, so no gate is loosened silently.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

SETTING_KEYS = ("width", "height", "spp", "max_depth")
CROSS_GATES = ("fail_mean", "fail_solid5", "warn_over10", "warn_flip_mean")
SELF_GATES = ("fail_mean", "fail_solid5", "fail_over10", "warn_flip_mean")
TIERS = {"cross": CROSS_GATES, "self": SELF_GATES}
KNOWN_EFFECTS = {"shadows", "reflection", "refraction", "soft_shadows", "fog", "dispersion",
                 "depth_of_field", "textures", "environment", "vertex_colours"}

#: The defaults of the issue, used when the manifest has no [defaults] table.
DEFAULT_SETTINGS = {"width": 320, "height": 240, "spp": 16, "max_depth": 5}
DEFAULT_GATES = {
    "cross": {"fail_mean": 1.0, "fail_solid5": 0.0005, "warn_over10": 0.01, "warn_flip_mean": 0.05},
    "self": {"fail_mean": 0.05, "fail_solid5": 0.0, "fail_over10": 0.001, "warn_flip_mean": 0.01},
}


class ManifestError(ValueError):
    """A manifest that cannot be used (the message names the file and the table)."""


@dataclass(frozen=True)
class SceneCase:
    """One scene of the suite, with its resolved settings and gates."""

    name: str
    path: Path
    description: str
    effects: tuple[str, ...]
    settings: dict
    gates: dict            # tier -> {gate: value}
    reasons: dict = field(default_factory=dict)   # what was overridden -> why


def _check_keys(table: dict, allowed: set, where: str) -> None:
    unknown = set(table) - allowed
    if unknown:
        raise ManifestError(f"{where}: unknown keys {sorted(unknown)}")


def _number(value, where: str, positive_int: bool = False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ManifestError(f"{where}: expected a number, got {value!r}")
    if positive_int and (not isinstance(value, int) or value < 0):
        raise ManifestError(f"{where}: expected a non-negative integer, got {value!r}")
    return value


def load_manifest(path: str | Path) -> list[SceneCase]:
    """Parse and validate a manifest; scene files are resolved relative to it and must exist."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ManifestError(f"{path}: no such manifest") from None
    except tomllib.TOMLDecodeError as exc:
        raise ManifestError(f"{path}: not valid TOML: {exc}") from None
    _check_keys(data, {"defaults", "scenes"}, str(path))
    defaults = data.get("defaults", {})
    _check_keys(defaults, set(SETTING_KEYS) | {"gates"}, f"{path} [defaults]")
    settings0 = {**DEFAULT_SETTINGS, **{k: defaults[k] for k in SETTING_KEYS if k in defaults}}
    gates0 = {tier: dict(DEFAULT_GATES[tier]) for tier in TIERS}
    for tier, table in defaults.get("gates", {}).items():
        if tier not in TIERS:
            raise ManifestError(f"{path} [defaults.gates]: unknown tier {tier!r} (cross or self)")
        _check_keys(table, set(TIERS[tier]), f"{path} [defaults.gates.{tier}]")
        gates0[tier].update({k: _number(v, f"{path} [defaults.gates.{tier}] {k}") for k, v in table.items()})

    scenes = data.get("scenes", {})
    if not scenes:
        raise ManifestError(f"{path}: no [scenes.NAME] tables")
    cases = []
    for name, table in scenes.items():
        where = f"{path} [scenes.{name}]"
        _check_keys(table, {"file", "effects", "description", "reason", "gates", *SETTING_KEYS}, where)
        if "file" not in table:
            raise ManifestError(f"{where}: missing `file`")
        scene_path = (path.parent / table["file"]).resolve()
        if not scene_path.is_file():
            raise ManifestError(f"{where}: scene file {table['file']!r} does not exist")
        effects = tuple(table.get("effects", ()))
        bad = set(effects) - KNOWN_EFFECTS
        if bad:
            raise ManifestError(f"{where}: unknown effects {sorted(bad)}")
        settings = dict(settings0)
        reasons = {}
        overridden = [k for k in SETTING_KEYS if k in table]
        for k in overridden:
            settings[k] = _number(table[k], f"{where} {k}", positive_int=True)
        if overridden:
            if not str(table.get("reason", "")).strip():
                raise ManifestError(f"{where}: overrides {', '.join(overridden)} without a `reason`")
            reasons["settings"] = table["reason"].strip()
        gates = {tier: dict(g) for tier, g in gates0.items()}
        for tier, gtable in table.get("gates", {}).items():
            gwhere = f"{where}.gates.{tier}"
            if tier not in TIERS:
                raise ManifestError(f"{gwhere}: unknown tier {tier!r} (cross or self)")
            _check_keys(gtable, set(TIERS[tier]) | {"reason"}, gwhere)
            changed = {k: _number(v, f"{gwhere} {k}") for k, v in gtable.items() if k != "reason"}
            if changed and not str(gtable.get("reason", "")).strip():
                raise ManifestError(f"{gwhere}: overrides {', '.join(changed)} without a `reason`")
            gates[tier].update(changed)
            if changed:
                reasons[f"gates.{tier}"] = gtable["reason"].strip()
        cases.append(SceneCase(name=name, path=scene_path, description=str(table.get("description", "")),
                               effects=effects, settings=settings, gates=gates, reasons=reasons))
    return cases
