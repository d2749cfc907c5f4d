"""Numeric text tables (``.csv``/``.txt``): separator and header detection, line numbers.

The fast path hands the rows to ``np.loadtxt`` (a C parser: 10⁶ rows in well under a
second); only when that fails does a Python pass walk the rows to find the first bad line
and say what is wrong with it.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import InputError

__all__ = ["parse_table"]


def parse_table(data: bytes) -> np.ndarray:
    """Parse a numeric table into an ``(N, d)`` float array, ``d >= 2``.

    Separators: commas, semicolons (then a comma inside a number is a decimal comma) or
    whitespace, detected from the first data row. Blank lines and lines starting with
    ``#`` are skipped; the first row may be a header.

    Raises
    ------
    InputError
        Binary or non-UTF-8 data, no rows, ragged rows, text where a number belongs, fewer
        than two columns, NaN or infinity; the message gives the line number.
    """
    if b"\x00" in data:
        raise InputError("binary data, not a text table")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})") from None
    rows: list[str] = []
    line_no: list[int] = []
    for k, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if s and not s.startswith("#"):
            rows.append(s)
            line_no.append(k)
    if not rows:
        raise InputError("no data rows")
    sep = _detect_separator(rows[1] if len(rows) > 1 and _is_header(rows[0]) else rows[0])
    if _is_header(rows[0]):
        rows, line_no = rows[1:], line_no[1:]
        if not rows:
            raise InputError("only a header row, no data")
    if sep == ";":
        rows = [r.replace(",", ".") for r in rows]
    try:
        arr = np.loadtxt(rows, delimiter=sep, dtype=float, ndmin=2, comments=None)
    except Exception:  # find and explain the bad line instead
        _explain_failure(rows, line_no, sep)
        raise InputError("could not parse the numbers") from None
    if arr.shape[1] < 2:
        raise InputError(f"need at least 2 numeric columns, found {arr.shape[1]} "
                         f"(line {line_no[0]})")
    finite = np.isfinite(arr).all(axis=1)
    if not finite.all():
        bad = int(np.argmin(finite))
        raise InputError(f"line {line_no[bad]}: not a finite number (NaN or infinity)")
    return arr


def _detect_separator(row: str) -> str | None:
    if ";" in row:
        return ";"
    if "," in row:
        return ","
    return None  # whitespace


def _split(row: str, sep: str | None) -> list[str]:
    return row.split(sep) if sep is not None else row.split()


def _is_number(token: str) -> bool:
    try:
        float(token.replace(",", "."))
    except ValueError:
        return False
    return True


def _is_header(row: str) -> bool:
    tokens = _split(row, _detect_separator(row))
    return not all(_is_number(t) for t in tokens)


def _explain_failure(rows: list[str], line_no: list[int], sep: str | None) -> None:
    width = None
    for row, k in zip(rows, line_no, strict=True):
        tokens = _split(row, sep)
        for tok in tokens:
            try:
                float(tok)
            except ValueError:
                raise InputError(f"line {k}: {tok.strip()[:40]!r} is not a number") from None
        if width is None:
            width = len(tokens)
        elif len(tokens) != width:
            raise InputError(f"line {k}: {len(tokens)} columns, earlier rows have {width}")
