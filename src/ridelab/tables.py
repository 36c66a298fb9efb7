"""Strict reading of numeric column files (CSV or whitespace-separated text).

Used for measured damper curves, measured road profiles and measured
vibration signals.  Every problem is reported as a :class:`ValueError` whose
message names the file, the line and the column, so the command line can print
it as the one line the user needs.
"""

from __future__ import annotations

import csv
import io
import math
import pathlib

import numpy as np


def read_table(path) -> tuple[list[str], np.ndarray]:
    """Read a table with a header row of column names and numeric rows.

    Parameters
    ----------
    path : str or path-like
        A CSV file (comma or semicolon separated) or whitespace-separated text.
        Lines starting with ``#`` and blank lines are skipped.  A file with no
        header (first row numeric) gets the column names ``"0"``, ``"1"``, ...

    Returns
    -------
    names : list of str
        Column names, stripped.
    data : ndarray, shape (rows, columns)
        The values, float.

    Raises
    ------
    ValueError
        If the file is missing, empty, ragged, names a column twice or has a
        non-numeric or non-finite cell.
    """
    path = pathlib.Path(path)
    text = read_text(path)
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no data (the file is empty)")
    first = lines[0][1]
    delim = "," if "," in first else (";" if ";" in first else None)

    def split(line: str) -> list[str]:
        if delim is None:
            return line.split()
        return [c.strip() for c in next(csv.reader(io.StringIO(line), delimiter=delim))]

    head = split(first)
    if all(_is_number(c) for c in head):
        names = [str(i) for i in range(len(head))]
        body = lines
    else:
        names = head
        body = lines[1:]
        seen = set()
        for n in names:
            if n in seen:
                raise ValueError(f"{path}, line {lines[0][0]}: column {n!r} appears twice in the "
                                 "header (each column needs its own name)")
            seen.add(n)
    if not body:
        raise ValueError(f"{path}: header but no data rows")
    rows = []
    for lineno, line in body:
        cells = split(line)
        if len(cells) != len(names):
            raise ValueError(
                f"{path}, line {lineno}: {len(cells)} values, the header has {len(names)} columns")
        row = []
        for name, cell in zip(names, cells):
            try:
                x = float(cell)
            except ValueError:
                raise ValueError(
                    f"{path}, line {lineno}, column {name!r}: {cell!r} is not a number") from None
            if not math.isfinite(x):
                raise ValueError(
                    f"{path}, line {lineno}, column {name!r}: {cell!r} is not a finite number")
            row.append(x)
        rows.append(row)
    return names, np.asarray(rows, dtype=float)


def read_text(path, what: str = "file") -> str:
    """The text of a UTF-8 file (a BOM is dropped), or a one-line ValueError naming it.

    Parameters
    ----------
    path : path-like
        The file.
    what : str
        What the file should be, for the messages ("file", "TOML study file").
    """
    path = pathlib.Path(path)
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ValueError(f"{path}: {what} not found") from None
    except IsADirectoryError:
        raise ValueError(f"{path}: is a directory, expected a {what}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text file (not UTF-8)") from None


def read_columns(path, required: list[str]) -> dict[str, np.ndarray]:
    """Read named columns from a table file (see :func:`read_table`).

    Parameters
    ----------
    path : str or path-like
        The file.
    required : list of str
        Column names that must be present.

    Returns
    -------
    dict
        ``{name: 1-D array}`` for the required columns.
    """
    names, data = read_table(path)
    missing = [r for r in required if r not in names]
    if missing:
        raise ValueError(
            f"{path}: missing column {missing[0]!r} (expected columns: {', '.join(required)}; "
            f"found: {', '.join(names)})")
    return {r: data[:, names.index(r)] for r in required}


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
