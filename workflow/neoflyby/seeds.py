"""Every random draw of the pipeline starts from a configured seed and the key of what is drawn for.

* :func:`derive` - an integer seed in [0, 2^31) from a configured seed and key parts (strings, numbers),
  stable across processes and platforms (CRC-32 of the parts joined by ``|``; Python's ``hash`` is salted).
* :func:`row_seed` - :func:`derive` for one flyby candidate row (designation, L-point, departure point and
  encounter epoch), so a candidate draws the same numbers whatever batch or order it is computed in.
* :func:`generator` - a numpy Generator from a seed and integer keys (``SeedSequence`` spawning).
* :func:`candidate_seed` - the impulsive stage's per-candidate GA seed (SHA-256 of the same key). It is
  kept as it is because changing it changes which GA path every candidate takes, i.e. the stage's results;
  it moves to :func:`row_seed` with the next deliberate rerun of the impulsive stage.
"""

from __future__ import annotations

import hashlib
import zlib

import numpy as np


def derive(seed: int, *parts) -> int:
    return int((int(seed) * 1_000_003 + zlib.crc32("|".join(map(str, parts)).encode())) % 2**31)


def row_seed(seed: int, row) -> int:
    return derive(seed, row["designation"], row["lpoint"], int(row["departure_index"]),
                  f"{float(row['ca_tdb_jd']):.6f}")


def generator(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), *map(int, key)]))


def candidate_seed(base: int, row) -> int:
    h = hashlib.sha256(f"{base}|{row['designation']}|{row['ca_tdb_jd']:.6f}|{row['lpoint']}|{int(row['departure_index'])}"
                       .encode()).hexdigest()
    return int(h[:8], 16)
