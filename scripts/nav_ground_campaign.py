"""Rule `ground_campaign`: pre-departure astrometric campaign of every analysed asteroid (02 section 3.4)."""
from neoflyby.design_rows import ephemeris_blocks
from neoflyby.io import read_parquet, write_artifact
from neoflyby.navigation import stage as ns
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = dict(sm.params.settings)
with rule_logging(sm.log[0], "ground_campaign") as log:
    imp = read_parquet(sm.input.impulsive)
    cases = ns.analysed_cases(imp, p) if len(imp) else imp
    log.info("read %s: %d analysed cases (dV <= %s m/s) of %d asteroids", sm.input.impulsive, len(cases),
             p["dv_max_analysed_ms"], cases["designation"].nunique() if len(cases) else 0)
    eph = ephemeris_blocks(read_parquet(sm.input.ephemerides), cases)
    g, _ = ns.ground_rows(cases, read_parquet(sm.input.catalog), read_parquet(sm.input.covariances), eph, None, p)
    if len(g):
        log.info("observable from the ground before departure: %d of %d; median 3-sigma %.0f -> %.0f km",
                 int(g["observable"].sum()), len(g), g["sigma3_before_km"].median(), g["sigma3_after_km"].median())
    cfg = {k: p[k] for k in ("ground", "dv_max_analysed_ms", "bodies", "gr")}
    write_artifact(sm.output[0], "ground_campaign", g, cfg, dict(sm.input.items()), counts={"rows": len(g)})
    log.info("wrote %s", sm.output[0])
