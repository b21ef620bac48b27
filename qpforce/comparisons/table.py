"""Writing and reading the results table (CSV in SCHEMA order, schema JSON beside it)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from .runner import atomic_write_text
from .schema import SCHEMA


def write_table(rows: list[dict], path: Path) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(SCHEMA), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in SCHEMA})
    atomic_write_text(path, buf.getvalue())
    schema = {name: {"type": t, "description": d} for name, (t, d) in SCHEMA.items()}
    atomic_write_text(path.with_suffix(".schema.json"), json.dumps(schema, indent=2))


def read_table(path: Path) -> list[dict]:
    """Rows with values converted to their schema types (empty -> None)."""
    out = []
    with open(path, newline="") as fh:
        for raw in csv.DictReader(fh):
            row = {}
            for key, text in raw.items():
                kind = SCHEMA.get(key, ("str", ""))[0]
                if text == "":
                    row[key] = None
                elif kind == "float":
                    row[key] = float(text)
                elif kind == "int":
                    row[key] = int(float(text))
                elif kind == "bool":
                    row[key] = text == "True"
                else:
                    row[key] = text
            out.append(row)
    return out
