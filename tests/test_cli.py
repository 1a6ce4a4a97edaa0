"""CLI: propagate agrees with the library; info reports the ephemeris; bad input exits 2."""
import json
import subprocess
import sys

import numpy as np

from neoflyby.cli import main
from neoflyby.ephem import de421


def test_propagate_matches_de421_earth_roughly(capsys):
    # Earth's DE421 state as a test particle for 30 days: the Moon's pull keeps it within ~1e3 km
    s0 = de421.helio_ecl_state(399, 0.0)
    assert main(["propagate", "--epoch-tdb-jd", "2451545.0", "--state", *map(str, s0), "--to-tdb-jd", "2451575.0",
                 "--bodies", "mercury", "venus", "moon", "mars", "jupiter", "saturn", "uranus", "neptune"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = de421.helio_ecl_state(399, 30 * 86400.0)
    assert np.linalg.norm(np.array(out["state"][:3]) - ref[:3]) < 2000.0
    assert out["frame"] == "ECLIPJ2000"


def test_info_and_bad_body():
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "info"], capture_output=True, text=True)
    info = json.loads(r.stdout)
    assert info["ephemeris"]["coverage_utc"][0].startswith("1899") and info["data_sources"]["ingest.source"]
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "propagate", "--epoch-tdb-jd", "2451545", "--state",
                        "1e8", "0", "0", "0", "30", "0", "--to-tdb-jd", "2451546", "--bodies", "vulcan"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "unknown perturbing body 'vulcan'" in r.stderr
