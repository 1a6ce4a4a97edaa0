"""Seeded single-line mutations of real MPC records, for the parser's fuzz test and its benchmark.

Two families:

* ``VISIBLE`` operators produce lines that break a rule the format or the
  physics states (length, printable ASCII, separator columns, the fixed-column
  number grammar, ranges, Kepler's third law, packed/readable designation
  agreement): the parser must reject every one with a reason, or - when the
  mutation happens to rebuild the original text - give identical values.
* ``INVISIBLE`` operators change a value inside the grammar and the ranges
  (a digit for a digit in an angle, a letter in the reference field, ...):
  no check can see them. They are measured by the benchmark, not asserted.

Columns are 1-based as in the MPC documentation (``../shared/data/README.md``).
"""

from __future__ import annotations

import numpy as np

# (first, last, decimal point column or None for integers, signed)
NUMERIC = {"H": (9, 13, 11, True), "G": (15, 19, 17, True), "M": (27, 35, 30, False), "peri": (38, 46, 41, False),
           "node": (49, 57, 52, False), "i": (60, 68, 63, False), "e": (71, 79, 72, False),
           "n": (81, 91, 83, False), "a": (93, 103, 96, False), "n_obs": (118, 122, None, False),
           "n_opp": (124, 126, None, False), "rms": (138, 141, 139, False)}
SEPARATORS = (8, 14, 20, 26, 36, 37, 47, 48, 58, 59, 69, 70, 80, 92, 104, 105, 107, 117, 123, 127, 137, 142, 146,
              150, 161, 166)
FREE_TEXT = [(108, 116), (143, 145), (147, 149), (151, 160)]   # reference, perturbers, computer
HOSTILE = list("abcxyzEeQ_,#/*:;!?%&=") + ["\t", "\x00", "\x7f"]
NON_ASCII = ["\xe9", "\xa0", "\xff", "\x80"]
TOKENS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e5", "1E-3", "1e999", "1_0", "1_000.0", "0x1A", "1,5",
          "1.2.3", "--1", "+-1", ". ", "1 2"]


def _put(line: str, a: int, b: int, txt: str) -> str:
    w = b - a + 1
    return line[: a - 1] + txt[-w:].rjust(w) + line[b:]


def _at_point(value: float, a: int, b: int, point: int) -> str:
    """``value`` written so its decimal point lands in column ``point`` of field a-b."""
    left, right = point - a, b - point
    txt = f"{value:.{right}f}"
    return txt.rjust(left + 1 + right) if len(txt) <= b - a + 1 else txt


def visible(line: str, rng: np.random.Generator) -> tuple[str, str]:
    """One visible mutation of ``line``: (operator name, mutated line)."""
    op = rng.choice(["hostile_char", "non_ascii", "delete", "insert", "truncate", "token", "range", "kepler",
                     "designation", "separator"])
    n = len(line)
    if op == "hostile_char":
        f = NUMERIC[rng.choice(list(NUMERIC))]
        c = int(rng.integers(f[0], f[1] + 1))
        ch = str(rng.choice(HOSTILE))
        return op, line[: c - 1] + ch + line[c:]
    if op == "non_ascii":
        c = int(rng.integers(1, n + 1))
        return op, line[: c - 1] + str(rng.choice(NON_ASCII)) + line[c:]
    if op == "delete":
        c = int(rng.integers(1, n + 1))
        return op, line[: c - 1] + line[c:]
    if op == "insert":
        c = int(rng.integers(1, n + 2))
        return op, line[: c - 1] + str(rng.choice(list("0123456789 .-"))) + line[c - 1:]
    if op == "truncate":
        return op, line[: int(rng.integers(0, n))]
    if op == "token":
        name = str(rng.choice(list(NUMERIC)))
        a, b = NUMERIC[name][:2]
        return f"token:{name}", _put(line, a, b, str(rng.choice(TOKENS)))
    if op == "range":
        name, value = [("H", 99.99), ("H", -9.5), ("G", 2.5), ("G", -3.0), ("M", 360.0), ("M", 721.0),
                       ("peri", 721.0), ("node", 400.0), ("i", 180.5), ("i", 200.0), ("e", 1.0),
                       ("e", 1.5), ("rms", 0.0), ("n_obs", 0), ("n_opp", 0)][int(rng.integers(0, 15))]
        a, b, point, _ = NUMERIC[name]
        txt = str(int(value)) if point is None else _at_point(value, a, b, point)
        return f"range:{name}", _put(line, a, b, txt)
    if op == "kepler":
        a, b, point, _ = NUMERIC["a"]
        av = float(line[a - 1 : b])
        return op, _put(line, a, b, _at_point(av * (1 + float(rng.choice([-1, 1])) * rng.uniform(1e-3, 0.3)),
                                             a, b, point))
    if op == "designation":
        packed = line[:7].strip()
        if len(packed) == 5:   # a number: change one of its digits
            c = int(rng.integers(2, 6))
            d = line[c - 1]
            new = str((int(d) + int(rng.integers(1, 10))) % 10)
            return op, line[: c - 1] + new + line[c:]
        c = int(rng.integers(5, 7))  # provisional: change the cycle digit
        d = line[c - 1]
        new = str((int(d) + int(rng.integers(1, 10))) % 10) if d.isdigit() else "7"
        return op, line[: c - 1] + new + line[c:]
    c = int(rng.choice(SEPARATORS))   # separator
    return op, line[: c - 1] + str(rng.choice(list("0123456789x.-"))) + line[c:]


def invisible(line: str, rng: np.random.Generator) -> tuple[str, str]:
    """One in-grammar value change no check can see: a digit for another in an angle, e, H, G, rms or a count,
    or a printable letter in a free-text field."""
    if rng.random() < 0.7:
        names = [f for f in ("H", "G", "M", "peri", "node", "i", "e", "rms", "n_obs", "n_opp")
                 if any(ch.isdigit() for ch in line[NUMERIC[f][0] - 1 : NUMERIC[f][1]])]
        name = str(rng.choice(names))
        a, b = NUMERIC[name][:2]
        cols = [c for c in range(a, b + 1) if line[c - 1].isdigit()]
        c = int(rng.choice(cols))
        new = str((int(line[c - 1]) + int(rng.integers(1, 10))) % 10)
        return f"digit:{name}", line[: c - 1] + new + line[c:]
    a, b = FREE_TEXT[int(rng.integers(0, len(FREE_TEXT)))]
    c = int(rng.integers(a, b + 1))
    return "free_text", line[: c - 1] + str(rng.choice(list("ABCXYZ0189"))) + line[c:]


def same_values(x: dict, y: dict) -> bool:
    """Field-by-field equality of two parsed records (NaN equal to NaN)."""
    if x.keys() != y.keys():
        return False
    for k in x:
        a, b = x[k], y[k]
        if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
            continue
        if a != b:
            return False
    return True
