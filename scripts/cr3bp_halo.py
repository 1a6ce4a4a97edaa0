"""Rule `halo`: corrected halo orbits about the configured L-points, with dense samples."""
from neoflyby.cr3bp import stage
from neoflyby.io import write_artifact
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
p = sm.params
with rule_logging(sm.log[0], "halo") as log:
    halos, samples, _ = stage.compute_halos(list(p.lpoints), p.family, list(p.extents_km), p.mu, p.length_unit_km,
                                            p.n_samples)
    for _, h in halos.iterrows():
        log.info("%s %s: period %.2f d, extents %.0f x %.0f x %.0f km, C = %.12f, stability index %.1f, "
                 "closure %.1e, Jacobi drift %.1e", h.lpoint, h.family, h.period_days, h.extent_x_km,
                 h.extent_y_km, h.extent_z_km, h.jacobi, h.stability_index, h.closure_err, h.jacobi_drift)
    cfg = {k: getattr(p, k) for k in ("mu", "length_unit_km", "lpoints", "family", "extents_km", "n_samples")}
    write_artifact(sm.output.halo, "halo", halos, cfg, model="Sun-EMB CR3BP", counts={"orbits": len(halos)})
    write_artifact(sm.output.samples, "halo_samples", samples, cfg, model="Sun-EMB CR3BP",
                   counts={"samples": len(samples)})
    log.info("wrote %s and %s", sm.output.halo, sm.output.samples)
