"""Writing a case file with updated support matrices, keeping everything else of the original text.

The ``stiffness`` and ``damping`` lines of the ``[support]`` table are replaced in place (a value may span several
lines) and a comment says where the new values come from; every other line, comments included, is kept. The new
text is parsed back and compared with the original document with only the two values changed; if the layout
defeats the in-place edit (an inline ``support = {...}`` table, dotted keys) the whole document is written with
``tomli_w`` instead (same content, comments lost).
"""

from __future__ import annotations

import re
import tomllib

import numpy as np

from ..errors import CaseError

_HEADER = re.compile(r"^\s*\[\s*support\s*\]\s*(#.*)?$")
_ANY_HEADER = re.compile(r"^\s*\[")


def _toml_value(a: np.ndarray) -> str:
    """A (member, 2, 2) array as a TOML nested array, floats at full precision."""
    def rec(x):
        return "[" + ", ".join(rec(y) for y in x) + "]" if np.ndim(x) else repr(float(x))
    return rec(np.asarray(a, dtype=float))


_UNITS = {"stiffness": "N/m", "damping": "N s/m"}


def _line(key: str, value) -> str:
    unit = _UNITS.get(key, "")
    return f"{key} = {_toml_value(value)}  # {unit} [pinion, gear] x [[xx, xy], [yx, yy]]".replace("#  [", "# [")


def _value_end(lines: list[str], start: int) -> int:
    """The index after the last line of the key/value pair beginning at ``lines[start]``."""
    for end in range(start + 1, len(lines) + 1):
        try:
            tomllib.loads("\n".join(lines[start:end]))
            return end
        except tomllib.TOMLDecodeError:
            continue
    return start + 1


def updated_case_text(text: str, values: dict[str, np.ndarray], note: str = "") -> str:
    """``text`` (a case file) with ``[support]`` keys set to the (member, 2, 2) arrays of ``values``
    (module docstring)."""
    doc = tomllib.loads(text)
    support = doc.get("support", {})
    if not isinstance(support, dict):
        raise CaseError("support: expected a table [support]")
    expected = {**doc, "support": {**support, **{k: np.asarray(v, dtype=float).tolist() for k, v in values.items()}}}
    lines = text.splitlines()
    new = None
    head = next((i for i, ln in enumerate(lines) if _HEADER.match(ln)), None)
    comment = [f"# {note}"] if note else []
    if head is not None:
        end = next((i for i in range(head + 1, len(lines)) if _ANY_HEADER.match(lines[i])), len(lines))
        body, i, done = [], head + 1, set()
        while i < end:
            m = re.match(r"^\s*(\w+)\s*=", lines[i])
            if m and m.group(1) in values:
                j = min(_value_end(lines, i), end)
                body.append(_line(m.group(1), values[m.group(1)]))
                done.add(m.group(1))
                i = j
            else:
                body.append(lines[i])
                i += 1
        extra = [_line(k, v) for k, v in values.items() if k not in done]
        new = "\n".join(lines[: head + 1] + comment + extra + body + lines[end:]) + "\n"
    elif "support" not in doc:
        new = (text.rstrip("\n") + "\n\n[support]\n"
               + "\n".join(comment + [_line(k, v) for k, v in values.items()]) + "\n")
    try:
        if new is not None and tomllib.loads(new) == expected:
            return new
    except tomllib.TOMLDecodeError:
        pass
    import tomli_w

    return (f"# {note}\n" if note else "") + tomli_w.dumps(expected)

