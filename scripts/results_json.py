"""The layout of the result JSONs kept in docs/results (tools/eval/results-json.ts writes the same in TypeScript):
one line per row, so a report of hundreds of rows is hundreds of lines, not tens of thousands.

    .venv/bin/python scripts/results_json.py FILE.json [...]    # rewrite files in this layout, values unchanged

A container is written on one line when every member is a scalar, or when it is an element of a list of objects
(a row of a table); any other container has one member per line, indented by one space a level.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _container(v) -> bool:
    return isinstance(v, (dict, list))


def dumps(value, indent: int = 0, inline: bool = False) -> str:
    """`value` as JSON text in the one-line-per-row layout (no trailing newline)."""
    if not _container(value):
        return json.dumps(value)
    members = list(value.items()) if isinstance(value, dict) else [(None, v) for v in value]
    if inline or not any(_container(v) for _, v in members):
        return json.dumps(value)
    rows = isinstance(value, list) and all(isinstance(v, dict) for v in value)
    pad = " " * (indent + 1)
    lines = [pad + ("" if k is None else json.dumps(k) + ": ") + dumps(v, indent + 1, rows) for k, v in members]
    open_, close = ("[", "]") if isinstance(value, list) else ("{", "}")
    return open_ + "\n" + ",\n".join(lines) + "\n" + " " * indent + close


def write(path: Path, value) -> None:
    Path(path).write_text(dumps(value) + "\n")


def main(argv: list[str] | None = None) -> int:
    files = [Path(a) for a in (sys.argv[1:] if argv is None else argv)]
    if not files:
        print(__doc__, file=sys.stderr)
        return 2
    for path in files:
        value = json.loads(path.read_text())
        text = dumps(value) + "\n"
        if json.loads(text) != value:  # cannot happen; the layout must never change a value
            raise SystemExit(f"results_json: {path}: the layout changed the data")
        path.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
