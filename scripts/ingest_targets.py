"""Rule `targets`: encounters of asteroids with H <= h_max, with diameters."""
from neoflyby.ingest import live, stage as ingest
from neoflyby.io import provenance, read_meta, read_parquet, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "targets") as log:
    ca = read_parquet(sm.input.close_approaches)
    log.info("read %s: %d encounters", sm.input.close_approaches, len(ca))
    # named targets (catalog.sbdb_objects): the survey's size cut does not apply to an object asked for by name
    t, counts = ingest.select_targets(ca, None if p.named else p.h_max, p.albedo_default)
    if p.named:
        log.info("kept %d encounters of %d named targets (no size cut: targets.h_max %.2f applies to a catalogue "
                 "survey, not to an object asked for by name); %d without H (left out)", len(t),
                 t["designation"].nunique(), p.h_max, counts["h_missing"])
    else:
        log.info("kept %d encounters of %d asteroids (H <= %.2f); %d above H max, %d without H (left out)",
                 len(t), t["designation"].nunique(), p.h_max, counts["h_above_max"], counts["h_missing"])
    up = read_meta(sm.input.close_approaches)
    inputs = dict(up.get("inputs", {}))
    if p.source == "live" or p.named:      # the published albedo and diameter where SBDB has them
        t, sizes = live.published_sizes(t, p.cache_dir, p.timeout_s, retries=p.retries, log=log,
                                        answer_files=list(p.sbdb_answer_files))
        counts.update(sizes)
        inputs["sbdb_physical"] = {"service": "sbdb", "queries": sizes["asteroids"]}
    meta = provenance("targets", {"h_max": p.h_max, "named": p.named, "albedo_default": p.albedo_default, "source": p.source,
                                  "upstream": up.get("config")}, inputs, counts=counts)
    write_parquet(t, sm.output[0], meta)
    log.info("wrote %s", sm.output[0])
