"""MPC packed-form decoders: numbers, provisional designations, epochs.

References: the MPC's "Packed Minor Planet Designations" and "Packed Dates"
documentation. All decoders raise :class:`PackedFormatError` with the
offending text; callers add file and line.
"""

from __future__ import annotations

_B62 = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
_CENTURY = {"I": 18, "J": 19, "K": 20}


class PackedFormatError(ValueError):
    """A packed MPC field that does not decode."""


def _b62(ch: str) -> int:
    i = _B62.find(ch)
    if i < 0:
        raise PackedFormatError(f"invalid base-62 character {ch!r}")
    return i


def unpack_number(packed: str) -> int:
    """'00433' -> 433, 'A0345' -> 100345, '~0000' -> 620000."""
    p = packed.strip()
    if len(p) != 5:
        raise PackedFormatError(f"packed number {packed!r} is not 5 characters")
    if p[0] == "~":
        v = 0
        for ch in p[1:]:
            v = v * 62 + _b62(ch)
        return 620000 + v
    if not p[1:].isdigit():
        raise PackedFormatError(f"packed number {packed!r} has non-digits after the first character")
    head = _b62(p[0])
    return head * 10000 + int(p[1:])


def unpack_provisional(packed: str) -> str:
    """'K11G00A' -> '2011 GA', 'J97X11F' -> '1997 XF11', 'PLS2040' -> '2040 P-L'."""
    p = packed.strip()
    if len(p) != 7:
        raise PackedFormatError(f"packed provisional designation {packed!r} is not 7 characters")
    if p[:3] in ("PLS", "T1S", "T2S", "T3S"):
        survey = {"PLS": "P-L", "T1S": "T-1", "T2S": "T-2", "T3S": "T-3"}[p[:3]]
        return f"{int(p[3:])} {survey}"
    if p[0] not in _CENTURY or not p[1:3].isdigit():
        raise PackedFormatError(f"packed provisional designation {packed!r}: bad century/year")
    year = _CENTURY[p[0]] * 100 + int(p[1:3])
    half, second = p[3], p[6]
    if not (half.isupper() and second.isalpha()):
        raise PackedFormatError(f"packed provisional designation {packed!r}: bad letters")
    if not p[5].isdigit():
        raise PackedFormatError(f"packed provisional designation {packed!r}: bad cycle count")
    cycle = _b62(p[4]) * 10 + int(p[5])
    if second.islower():
        raise PackedFormatError(f"packed provisional designation {packed!r}: lower-case order letter")
    return f"{year} {half}{second}{cycle if cycle else ''}"


def unpack_designation(packed: str) -> tuple[int | None, str | None]:
    """Return (number, provisional) from the 1-7 column field."""
    p = packed.strip()
    if len(p) == 5:
        return unpack_number(p), None
    if len(p) == 7:
        return None, unpack_provisional(p)
    raise PackedFormatError(f"designation field {packed!r} is neither a 5-char number nor a 7-char provisional")


def unpack_epoch(packed: str) -> tuple[int, int, int]:
    """'K1972' -> (2019, 7, 2). Raises on unknown century, month or day."""
    p = packed.strip()
    if len(p) != 5:
        raise PackedFormatError(f"packed epoch {packed!r} is not 5 characters")
    if p[0] not in _CENTURY:
        raise PackedFormatError(f"packed epoch {packed!r}: unknown century letter {p[0]!r}")
    if not p[1:3].isdigit():
        raise PackedFormatError(f"packed epoch {packed!r}: year digits expected")
    year = _CENTURY[p[0]] * 100 + int(p[1:3])
    month = _b62(p[3])
    day = _b62(p[4])
    if not 1 <= month <= 12:
        raise PackedFormatError(f"packed epoch {packed!r}: month {month} out of range")
    if not 1 <= day <= 31:
        raise PackedFormatError(f"packed epoch {packed!r}: day {day} out of range")
    return year, month, day


def pack_number(number: int) -> str:
    """433 -> '00433', 100345 -> 'A0345', 620000 -> '~0000' (the inverse of :func:`unpack_number`)."""
    n = int(number)
    if n < 1:
        raise PackedFormatError(f"number {number!r} is not a positive minor-planet number")
    if n < 100000:
        return f"{n:05d}"
    if n < 620000:
        return f"{_B62[n // 10000]}{n % 10000:04d}"
    k, s = n - 620000, ""
    for _ in range(4):
        k, r = divmod(k, 62)
        s = _B62[r] + s
    if k:
        raise PackedFormatError(f"number {number!r} is beyond the packed form's range (15,396,335)")
    return "~" + s


def pack_provisional(designation: str) -> str:
    """'2011 GA' -> 'K11G00A', '1997 XF11' -> 'J97X11F', '2024 YR4' -> 'K24Y04R' (the inverse of
    :func:`unpack_provisional` for the usual 'YYYY LL[n]' form; survey designations are not packed here)."""
    import re

    m = re.fullmatch(r"(\d{4}) ([A-HJ-Y])([A-HJ-Z])(\d*)", str(designation).strip())
    if not m:
        raise PackedFormatError(f"provisional designation {designation!r} is not of the form 'YYYY LL[n]'")
    year, half, second, cyc = int(m[1]), m[2], m[3], int(m[4] or 0)
    century = {v: k for k, v in _CENTURY.items()}.get(year // 100)
    if century is None or cyc >= 620:
        raise PackedFormatError(f"provisional designation {designation!r}: year or cycle count out of range")
    return f"{century}{year % 100:02d}{half}{_B62[cyc // 10]}{cyc % 10}{second}"
