"""Safe SDL text from arbitrary source names (USD prim paths, material names, file names).

Everything the writer puts into SDL that came from outside goes through here,
so no name or path can end a comment, start a directive (``#include``,
``#fopen``, ``#macro``, ``#declare`` ...) or break out of a string:

- `NameTable.identifier` makes identifiers: only ``[A-Za-z0-9_]``, an uppercase
  kind prefix (POV-Ray keywords and built-in identifiers are all lowercase, and
  identifiers must not start with a digit), at most `MAX_IDENTIFIER` characters
  (POV-Ray refuses identifiers longer than about 200), unique within one file
  and deterministic (the same sequence of requests gives the same identifiers).
- `comment` makes the text of a ``//`` line comment: printable ASCII only, no
  ``#``, and none of ``//``, ``/*``, ``*/``; everything else is written as a
  ``\\uXXXX`` escape, so the original stays readable.
- `string_literal` makes a quoted SDL string with POV-Ray's escapes.
"""

from __future__ import annotations

import re

#: Longest identifier written (POV-Ray 3.7.0.10 rejects 256 characters as "String too long").
MAX_IDENTIFIER = 64

_NOT_IDENT = re.compile(r"[^A-Za-z0-9_]+")
_COMMENT_SAFE = set(map(chr, range(0x20, 0x7F))) - {"#", "\\"}


def _escape_char(c: str) -> str:
    code = ord(c)
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"


def comment(text: str) -> str:
    """`text` made safe to follow ``//`` on one line (see the module docstring)."""
    out = "".join(c if c in _COMMENT_SAFE else _escape_char(c) for c in str(text))
    # A "/" or "*" next to another one could open or close a comment: escape the second of the pair.
    out = out.replace("//", "/\\u002f").replace("/*", "/\\u002a").replace("*/", "*\\u002f")
    return out


def string_literal(text: str) -> str:
    """`text` as a double-quoted SDL string: quotes, backslashes and control/non-ASCII characters escaped."""
    special = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\r": "\\r", "\t": "\\t"}
    body = []
    for c in str(text):
        if c in special:
            body.append(special[c])
        elif 0x20 <= ord(c) < 0x7F:
            body.append(c)
        elif ord(c) <= 0xFFFF:
            body.append(f"\\u{ord(c):04x}")
        else:
            body.append("?")  # POV-Ray strings have no escape beyond the BMP
    return '"' + "".join(body) + '"'


def sanitise(source: str) -> str:
    """The identifier characters of `source`: runs of anything else become one ``_``, ends trimmed."""
    return _NOT_IDENT.sub("_", str(source)).strip("_")


class NameTable:
    """Unique SDL identifiers for one file.

    `identifier(prefix, source)` returns ``<prefix>_<sanitised source>``, shortened
    to `MAX_IDENTIFIER` and suffixed ``_2``, ``_3``... when that identifier is taken
    (two sources that sanitise alike, or one source asked for twice).
    """

    def __init__(self):
        self._used: set[str] = set()

    def identifier(self, prefix: str, source: str) -> str:
        if not re.fullmatch(r"[A-Z][A-Za-z0-9]*", prefix):
            raise ValueError(f"identifier prefix must start uppercase and be alphanumeric: {prefix!r}")
        stem = f"{prefix}_{sanitise(source)}".rstrip("_")[:MAX_IDENTIFIER]
        name, n = stem, 1
        while name in self._used:
            n += 1
            suffix = f"_{n}"
            name = stem[:MAX_IDENTIFIER - len(suffix)] + suffix
        self._used.add(name)
        return name
