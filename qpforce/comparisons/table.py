"""Writing and reading the results table (CSV in SCHEMA order, schema JSON beside it)."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

from ..errors import ConfigError
from ..paths import atomic_write_text
from .schema import SCHEMA


def write_table(rows: list[dict], path: str | Path) -> None:
    path = Path(path)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(SCHEMA), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in SCHEMA})
    atomic_write_text(path, buf.getvalue())
    schema = {name: {"type": t, "description": d} for name, (t, d) in SCHEMA.items()}
    atomic_write_text(path.with_suffix(".schema.json"), json.dumps(schema, indent=2))


def read_table(path: str | Path) -> list[dict]:
    """Rows with values converted to their schema types (empty -> None); a ``ConfigError``
    for a path that is no results table (missing, a directory, another file's header) or a
    value that is not of its column's type (``fell`` neither True nor False was read as
    False)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no results table at {str(path)!r} ("
                          f"{'a directory' if path.is_dir() else 'no such file'}): give a "
                          f"comparison's results.csv, e.g. runs/compare/results.csv")
    out = []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        missing = [key for key in ("key", "status") if key not in (reader.fieldnames or ())]
        if missing:
            raise ConfigError(f"{str(path)!r} is no results table: its header lacks "
                              f"{', '.join(missing)} (a comparison's results.csv starts with "
                              f"{', '.join(list(SCHEMA)[:3])}, ...)")
        for raw in reader:
            row = {}
            if None in raw:  # csv's key for the fields beyond the header's
                raise ConfigError(f"{str(path)!r}, line {reader.line_num}: more fields than "
                                  f"the header's {len(reader.fieldnames or ())}{_EDITED}")
            for key, text in raw.items():
                kind = SCHEMA.get(key, ("str", ""))[0]
                if text == "" or text is None:  # None: a row shorter than the header
                    row[key] = None
                    continue
                try:
                    row[key] = _typed(kind, text)
                except ValueError:
                    raise ConfigError(f"{str(path)!r}, line {reader.line_num}: column {key!r} "
                                      f"holds {text!r:.40}, not {_KINDS[kind]}{_EDITED}"
                                      ) from None
            out.append(row)
    return out


_EDITED = (" (a results table as a comparison writes it has none such; running the "
           "comparison again rewrites it from its cells)")
_KINDS = {"float": "a number", "int": "an integer", "bool": "True or False", "str": "text"}


def _typed(kind: str, text: str):
    """A table cell's text as its schema type (``kind``); ``ValueError`` if it is none."""
    if kind == "float":
        return float(text)
    if kind == "int":
        value = float(text)
        if not value.is_integer():  # NaN, inf and 1.5 too
            raise ValueError(text)
        return int(value)
    if kind == "bool":
        if text not in ("True", "False"):
            raise ValueError(text)
        return text == "True"
    return text
