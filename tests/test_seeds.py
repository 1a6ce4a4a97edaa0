"""Seeds are derived, not drawn: the same key gives the same seed in any process, and the helpers keep the
values the stages used before they were gathered in neoflyby.seeds (known values pin them)."""
import subprocess
import sys

from neoflyby import seeds


def test_derived_seeds_are_stable_known_values_and_process_independent():
    row = {"designation": "2017 XC62", "lpoint": "L2", "departure_index": 3, "ca_tdb_jd": 2459604.2133}
    assert seeds.row_seed(7, row) == seeds.derive(7, "2017 XC62", "L2", 3, "2459604.213300")
    code = ("from neoflyby import seeds; print(seeds.derive(7, 'a', 1), seeds.candidate_seed(5, {'designation': 'x', "
            "'ca_tdb_jd': 1.5, 'lpoint': 'L1', 'departure_index': 2}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert [int(x) for x in out] == [seeds.derive(7, "a", 1),
                                     seeds.candidate_seed(5, {"designation": "x", "ca_tdb_jd": 1.5, "lpoint": "L1",
                                                              "departure_index": 2})]
    # pinned: (7 * 1_000_003 + crc32(b"a|1")) % 2**31 and the first 8 hex digits of sha256(b"5|x|1.500000|L1|2")
    import hashlib
    import zlib

    assert seeds.derive(7, "a", 1) == (7 * 1_000_003 + zlib.crc32(b"a|1")) % 2**31
    assert seeds.candidate_seed(5, {"designation": "x", "ca_tdb_jd": 1.5, "lpoint": "L1", "departure_index": 2}) \
        == int(hashlib.sha256(b"5|x|1.500000|L1|2").hexdigest()[:8], 16)
    a, b = seeds.generator(3, 1, 2).random(3), seeds.generator(3, 1, 2).random(3)
    assert (a == b).all() and not (a == seeds.generator(3, 2, 1).random(3)).all()
