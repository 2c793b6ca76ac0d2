"""The manifest refuses silent overrides; gates turn statistics into PASS/WARN/FAIL."""

from pathlib import Path

import pytest

from ci.gates import FAIL, PASS, WARN, judge, worst
from ci.manifest import DEFAULT_GATES, ManifestError, load_manifest

ROOT = Path(__file__).resolve().parents[2]


def _write(tmp_path, text, scene="a.usda"):
    (tmp_path / scene).write_text("#usda 1.0\n")
    p = tmp_path / "manifest.toml"
    p.write_text(text)
    return p


def test_defaults_and_override_with_reason(tmp_path):
    p = _write(tmp_path, """
[scenes.a]
file = "a.usda"
effects = ["shadows"]
height = 180
reason = "non-square on purpose"
[scenes.a.gates.cross]
fail_mean = 1.5
reason = "measured: silhouette aliasing"
""")
    (case,) = load_manifest(p)
    assert case.settings == {"width": 320, "height": 180, "spp": 16, "max_depth": 5}
    assert case.gates["cross"]["fail_mean"] == 1.5
    assert case.gates["cross"]["fail_solid5"] == DEFAULT_GATES["cross"]["fail_solid5"]
    assert case.reasons == {"settings": "non-square on purpose", "gates.cross": "measured: silhouette aliasing"}


@pytest.mark.parametrize("text,message", [
    ('[scenes.a]\nfile = "a.usda"\nspp = 4\n', "without a `reason`"),
    ('[scenes.a]\nfile = "a.usda"\n[scenes.a.gates.cross]\nfail_mean = 3.0\n', "without a `reason`"),
    ('[scenes.a]\nfile = "missing.usda"\n', "does not exist"),
    ('[scenes.a]\nfile = "a.usda"\ncolour = 1\n', "unknown keys"),
    ('[scenes.a]\nfile = "a.usda"\neffects = ["magic"]\n', "unknown effects"),
    ('[scenes.a]\nfile = "a.usda"\n[scenes.a.gates.other]\nfail_mean = 1\nreason = "x"\n', "unknown tier"),
    ('[scenes.a\n', "not valid TOML"),
    ('', "no [scenes.NAME] tables"),
])
def test_bad_manifests_are_refused_with_the_table_named(tmp_path, text, message):
    p = _write(tmp_path, text)
    with pytest.raises(ManifestError, match=message.replace("[", r"\[").replace("]", r"\]")) as exc:
        load_manifest(p)
    assert str(p) in str(exc.value)


def test_the_repository_manifest_is_valid_and_lists_every_scene():
    cases = load_manifest(ROOT / "scenes" / "manifest.toml")
    listed = {c.path.name for c in cases}
    on_disk = {p.name for p in (ROOT / "scenes").glob("*.usda")}
    assert on_disk <= listed, f"scenes missing from the manifest: {sorted(on_disk - listed)}"
    assert len(cases) >= 20


def test_judge():
    gates = DEFAULT_GATES["cross"]
    ok = {"mean": 0.2, "solid_5": 0.0, "over_10": 0.0, "flip_mean": 0.01}
    assert judge(ok, gates).status == PASS
    v = judge({**ok, "mean": 1.2}, gates)
    assert v.status == FAIL and "mean Delta E 2000 1.200 > 1.000 (fail_mean)" in v.broken
    assert judge({**ok, "solid_5": 0.001}, gates).status == FAIL
    w = judge({**ok, "over_10": 0.02}, gates)
    assert w.status == WARN and w.warned and not w.broken
    assert judge(ok, gates, problems=["NaN in test image"]).status == FAIL
    assert worst(PASS, WARN) == WARN and worst(WARN, FAIL, PASS) == FAIL
