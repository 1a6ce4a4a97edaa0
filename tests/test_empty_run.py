"""An empty population (no Earth encounter in the window, no candidate, no feasible design) is one behaviour
for the whole DAG: every stage writes its tables with their columns and no rows, and the report says at its
top why the run is empty, naming the keys to change (issue 35, "empty and unknown inputs").

The stage functions that used to fail on an empty input are tested one by one here (fast); the whole DAG on a
one-day window with no encounter runs in the long test (about 90 s on 2 cores; CI's long step).
"""
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import ROOT, catalog_path

from neoflyby.artifacts import get as artifact
from neoflyby.config import ConfigError, load_config, load_overlay
from neoflyby.ingest.mpc import check_catalog_select
from neoflyby.design_rows import COLUMNS, KEY


def test_prune_with_no_target_gives_tables_with_their_columns():
    from neoflyby.prune import stage as prune

    targets = pd.DataFrame(columns=["designation", "ca_tdb_jd", "H", "diameter_m"])
    eph = pd.DataFrame(columns=["designation", "ca_tdb_jd", "tdb_jd", "x", "y", "z", "vx", "vy", "vz"])
    man = pd.DataFrame(columns=["lpoint", "departure_index", "dv_ms", "t_days", "x", "y", "z", "vx", "vy", "vz"])
    cand, pairs = prune.prune(targets, eph, man, 58.13, 0.02, (2458700.0, 2459000.0))
    assert len(cand) == len(pairs) == 0
    need = set(artifact("candidates").keys) | {"min_dist_au", "closest_tdb_jd"}
    assert need <= set(cand.columns) and need <= set(pairs.columns)
    moid, flag = prune.earth_moid(pd.DataFrame(columns=["epoch_tdb_jd", "a_au", "e", "i_deg", "node_deg",
                                                        "peri_deg"]))
    assert moid.shape == flag.shape == (0,)


def test_design_tables_keep_their_schema_when_empty():
    from neoflyby.flyby_catalogue.stage import PER_ASTEROID_COLS, per_asteroid
    from neoflyby.design_rows import finish_rows
    from neoflyby.impulsive.stage import select_designs
    from neoflyby.refine.stage import _refine_finish

    rows = finish_rows([], also=["tof_level_days"])
    assert list(rows.columns[:len(COLUMNS)]) == COLUMNS and "tof_level_days" in rows.columns and rows.empty
    assert rows["designation"].dtype == object and rows["departure_index"].dtype == np.int64
    # the selection over an empty search, and a merge on the key with a typed table, both work
    sel = select_designs(rows, 60.0, 150.0)
    assert sel.empty and "tof_level_days" not in sel.columns
    other = pd.DataFrame({"designation": ["a"], "ca_tdb_jd": [1.0], "lpoint": ["L1"], "departure_index": [0]})
    assert rows.merge(other, on=KEY, how="left").empty
    ref = _refine_finish([])
    assert ref.empty and set(COLUMNS) <= set(ref.columns) and "dv_impulsive_ms" in ref.columns
    pa = per_asteroid(rows, pd.DataFrame(columns=["designation", "ca_tdb_jd", "ca_utc", "H", "diameter_m",
                                                  "ca_dist_au"]), "cr3bp")
    assert pa.empty and list(pa.columns) == PER_ASTEROID_COLS


def test_empty_run_reason_names_the_keys(tmp_path):
    from neoflyby.io import ArtifactError, provenance, write_parquet
    from neoflyby.report.stage import empty_run_reason

    cfg = load_config(None)
    inp = {"targets": tmp_path / "targets.parquet"}
    write_parquet(pd.DataFrame(columns=list(artifact("targets").columns_required())), inp["targets"],
                  provenance("targets", {}, {}))
    why = empty_run_reason(inp, cfg)
    assert "window.start_utc" in why and "close_approaches.dist_max_au" in why and "targets.h_max" in why
    assert empty_run_reason({}, cfg) is None     # nothing built yet: no claim
    # an empty table must still carry its registry columns
    with pytest.raises(ArtifactError, match="lacks required column"):
        write_parquet(pd.DataFrame({"designation": []}), tmp_path / "t2.parquet", provenance("targets", {}, {}))


def test_catalog_select_unknown_name_is_refused_at_start_up():
    cfg = load_config(None)
    cfg["catalog"]["select"] = ["Apophis", "2011 GA", "Nosuchrock"]
    with pytest.raises(ConfigError, match=r"catalog.select: \['Nosuchrock'\] not in the catalogue"):
        check_catalog_select(cfg)
    cfg["catalog"]["select"] = ["Apophis", "99942", "099942", "(1036) Ganymed", "2017 XC62"]
    check_catalog_select(cfg)                      # all known (a number with leading zeros too): no error
    # ... as the catalogue rule's exact lookup reads it
    from neoflyby.ingest.mpc import find_asteroid

    cat = pd.DataFrame({"designation": ["(99942) Apophis"], "name": ["Apophis"], "provisional": ["2004 MN4"],
                        "number": [99942]})
    assert find_asteroid(cat, "099942")["name"] == "Apophis"
    # the workflow itself stops at start-up with that one message (dry run: nothing computed)
    r = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory",
                        str(ROOT), "-n", "--config", "catalog={select: [Nosuchrock]}"], capture_output=True,
                       text=True, timeout=300, cwd=ROOT)
    assert r.returncode != 0 and "catalog.select: ['Nosuchrock'] not in the catalogue" in r.stderr + r.stdout


@pytest.mark.long
def test_whole_dag_on_a_window_without_encounter(tmp_path):
    """The test overlay on a one-day window without an Earth encounter (studies 01/02 only): the run
    succeeds, every design table is empty with its registry columns, the report's top names the cause and
    the keys, the reproduction rows say "no data", and the CLI answers "no flyby matches"."""
    from neoflyby import cli

    cfg = load_overlay(ROOT / "tests" / "config" / "config.yaml")
    cfg["data"]["catalog_path"] = str(catalog_path())
    cfg["window"] = {**cfg["window"], "start_utc": "2019-07-03", "end_utc": "2019-07-04"}
    cfg["scope"] = {"tours": False, "mass": False}
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    r = subprocess.run([sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory",
                        str(tmp_path), "--configfile", str(p), "--cores", "2"], capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    res = tmp_path / "results"
    for name, model in (("targets", None), ("candidates", None), ("impulsive_cr3bp", None),
                        ("impulsive_ephemeris", None), ("low_thrust_{model}", "cr3bp"),
                        ("multi_impulse_{model}", "cr3bp"), ("quasi_impulsive_{model}", "ephemeris"),
                        ("navigation_baseline", None), ("flyby_catalogue", None)):
        a = artifact(name)
        df = pd.read_parquet(tmp_path / a.format(model=model))
        assert df.empty and set(a.columns_required()) <= set(df.columns), (name, set(a.columns_required())
                                                                          - set(df.columns))
    page = (res / "report" / "index.html").read_text()
    assert "This run has no flyby:" in page and "window.start_utc" in page
    assert "no data (no Earth encounter" in page
    assert cli.main(["flybys", "--results", str(res)]) == 0
