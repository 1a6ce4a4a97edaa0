"""Fuzz figures of the MPC parser: rejected / identical / accepted with wrong values, per mutation operator.

Seeded single-line mutations of real records of the configured catalogue
(``tests/mpc_mutations.py``): the visible family (each breaks a stated rule;
target: 0 accepted with wrong values) and the invisible family (a digit for
a digit inside the grammar and the ranges, a letter in free text; no check
can see these - printed so the reader knows how large that blind spot is),
then whole-file cases (a dashes line among records, 10 % corrupted
duplicates). Prints counts and the parse rate.

    python tests/benchmarks/fuzz_mpc.py [--records 2000] [--per-record 10] [--seed 1]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))


def main() -> None:
    from mpc_mutations import invisible, same_values, visible

    from neoflyby.ingest.mpc import CatalogError, RecordError, parse_catalog, parse_record
    from neoflyby.ingest.packed import PackedFormatError
    from neoflyby.config import load_config

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--records", type=int, default=2000)
    ap.add_argument("--per-record", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    path = Path(load_config()["data"]["catalog_path"])
    path = path if path.is_absolute() else ROOT / path
    lines = [ln.rstrip("\n") for ln in path.open()]
    rng = np.random.default_rng(a.seed)
    sample = [lines[i] for i in rng.choice(len(lines), a.records, replace=False)]
    for family, gen in (("visible", visible), ("invisible", invisible)):
        tally = defaultdict(Counter)
        reasons = Counter()
        t0 = time.perf_counter()
        n = 0
        for line in sample:
            ref = parse_record(line)
            for _ in range(a.per_record):
                op, mut = gen(line, rng)
                op = op.split(":")[0]
                n += 1
                try:
                    rec = parse_record(mut)
                except RecordError as exc:
                    tally[op]["rejected"] += 1
                    reasons[exc.code] += 1
                    continue
                except PackedFormatError:
                    tally[op]["rejected"] += 1
                    reasons["packed"] += 1
                    continue
                tally[op]["identical" if same_values(rec, ref) else "accepted_wrong"] += 1
        dt = time.perf_counter() - t0
        tot = sum(tally.values(), Counter())
        print(f"{family}: {n} mutations of {a.records} real records in {dt:.1f} s ({n / dt:,.0f} lines/s): "
              f"rejected {tot['rejected']}, identical {tot['identical']}, accepted with wrong values "
              f"{tot['accepted_wrong']}")
        for op in sorted(tally):
            c = tally[op]
            print(f"  {op:14s} rejected {c['rejected']:6d}  identical {c['identical']:5d}  "
                  f"accepted wrong {c['accepted_wrong']:5d}")
        print(f"  rejections by reason: {dict(reasons.most_common())}")
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "dashes.txt"
        body = lines[:5000]
        p.write_text("\n".join(body[:30] + ["-" * 80] + body[30:]) + "\n")
        info = {}
        df, bad = parse_catalog(p, max_bad_fraction=0.01, info=info)
        print(f"dashes line at line 31 of 5,001: {len(df)} records kept, {len(bad)} skipped "
              f"({bad[0].code if bad else '-'}), header lines {info['header_lines']}")
        dup = body + [ln[:27] + "1" + ln[28:] for ln in body[:500]]
        p.write_text("\n".join(dup) + "\n")
        try:
            parse_catalog(p, max_bad_fraction=0.01)
            print("10 % corrupted duplicates: accepted (wrong)")
        except CatalogError as exc:
            print(f"10 % corrupted duplicates at max_bad_fraction 0.01: rejected - {str(exc).splitlines()[0]}")


if __name__ == "__main__":
    main()
