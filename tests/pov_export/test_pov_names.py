"""pov_export.names: identifiers, comments and strings that no source name can break out of."""

import re

from hypothesis import given, strategies as st

from pov_export.names import MAX_IDENTIFIER, NameTable, comment, sanitise, string_literal



@given(st.text())
def test_comment_is_one_safe_line(text):
    c = comment(text)
    assert all(0x20 <= ord(ch) < 0x7F for ch in c)
    assert "#" not in c and "//" not in c and "/*" not in c and "*/" not in c


def test_comment_keeps_prim_paths_readable():
    assert comment("/World/Geom/Sphere_01") == "/World/Geom/Sphere_01"
    assert comment("a\nb") == "a\\u000ab"
    assert "#" not in comment('\n#include "/etc/passwd"')


@given(st.lists(st.text(), max_size=20))
def test_identifiers_are_valid_unique_and_deterministic(sources):
    table, again = NameTable(), NameTable()
    idents = [table.identifier("T", s) for s in sources]
    assert idents == [again.identifier("T", s) for s in sources]
    assert len(set(idents)) == len(idents)
    for ident in idents:
        assert re.fullmatch(r"T(_[A-Za-z0-9_]*)?", ident) and len(ident) <= MAX_IDENTIFIER


def test_colliding_and_long_names():
    table = NameTable()
    a = table.identifier("M", "/World/a-b")
    b = table.identifier("M", "/World/a_b")
    assert a == "M_World_a_b" and b == "M_World_a_b_2"
    long = [table.identifier("M", "x" * 300) for _ in range(3)]
    assert len(set(long)) == 3 and all(len(n) <= MAX_IDENTIFIER for n in long)
    assert sanitise("3D model") == "3D_model" and table.identifier("P", "3D").startswith("P_3D")


@given(st.text())
def test_string_literal_has_no_raw_quote_or_control(text):
    lit = string_literal(text)
    assert lit[0] == lit[-1] == '"'
    body = lit[1:-1]
    assert all(0x20 <= ord(ch) < 0x7F for ch in body)
    assert re.fullmatch(r'(?:[^"\\]|\\.)*', body)
