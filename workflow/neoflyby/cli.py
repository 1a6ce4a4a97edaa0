"""``neoflyby`` command line: thin wrappers over the package.

States are heliocentric ECLIPJ2000, km and km/s; epochs TDB Julian dates.
Output is JSON on stdout; errors go to stderr with exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys


def _cmd_propagate(a) -> dict:
    from . import timescales as ts
    from .dynamics import nbody

    ctx = nbody.make_context(bodies=a.bodies, gr=not a.no_gr)
    t0, t1 = float(ts.jd_to_et(a.epoch_tdb_jd)), float(ts.jd_to_et(a.to_tdb_jd))
    out = {"epoch_tdb_jd": a.to_tdb_jd, "frame": "ECLIPJ2000", "center": "Sun", "units": "km, km/s",
           "bodies": list(a.bodies), "gr": not a.no_gr}
    if a.stm:
        s, phi = nbody.propagate_state(ctx, t0, a.state, t1, rtol=a.rtol, stm=True)
        out["stm"] = phi.tolist()
    else:
        s = nbody.propagate_state(ctx, t0, a.state, t1, rtol=a.rtol)
    out["state"] = [float(x) for x in s]
    return out


def _cmd_info(a) -> dict:
    from importlib.metadata import PackageNotFoundError, version

    from . import __version__
    from .config import load_config
    from .ephem import de421
    from .timescales import tdb_jd_to_utc_iso

    vers = {}
    for pkg in ("numpy", "scipy", "numba", "spiceypy", "skyfield-data", "astropy", "pandas", "pyarrow", "snakemake"):
        try:
            vers[pkg] = version(pkg)
        except PackageNotFoundError:
            vers[pkg] = None
    lo, hi = de421.coverage_tdb_jd()
    cfg = load_config(a.config)
    return {
        "neoflyby": __version__,
        "packages": vers,
        "ephemeris": {"file": str(de421.kernel_path()), "sha256": de421.kernel_sha256(),
                      "coverage_tdb_jd": [lo, hi], "coverage_utc": [tdb_jd_to_utc_iso(lo), tdb_jd_to_utc_iso(hi)]},
        "data_sources": {"ingest.source": cfg["ingest"]["source"], "catalog_path": cfg["data"]["catalog_path"],
                         "cache_dir": cfg["ingest"]["cache_dir"],
                         "live_services": ["mpc NEA.txt", "cneos cad.api", "jpl sbdb.api", "jpl horizons.api"]},
    }


def build_parser() -> argparse.ArgumentParser:
    from .dynamics.nbody import DEFAULT_PERTURBERS

    p = argparse.ArgumentParser(prog="neoflyby", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    pr = sub.add_parser("propagate", help="propagate a heliocentric ECLIPJ2000 state in the n-body model")
    pr.add_argument("--epoch-tdb-jd", type=float, required=True)
    pr.add_argument("--state", type=float, nargs=6, required=True, metavar=("X", "Y", "Z", "VX", "VY", "VZ"),
                    help="km and km/s")
    pr.add_argument("--to-tdb-jd", type=float, required=True)
    pr.add_argument("--bodies", nargs="*", default=list(DEFAULT_PERTURBERS))
    pr.add_argument("--no-gr", action="store_true", help="drop the 1PN solar term")
    pr.add_argument("--rtol", type=float, default=1e-12)
    pr.add_argument("--stm", action="store_true", help="also print the 6x6 state-transition matrix")
    pr.set_defaults(func=_cmd_propagate)
    inf = sub.add_parser("info", help="package versions, ephemeris file and coverage, data sources")
    inf.add_argument("--config", default=None, help="config file (default config/config.yaml)")
    inf.set_defaults(func=_cmd_info)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        out = args.func(args)
    except (ValueError, KeyError, RuntimeError, FileNotFoundError) as exc:
        print(f"neoflyby {args.command}: {exc}", file=sys.stderr)
        return 2
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
