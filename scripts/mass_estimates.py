"""Rule `mass_estimates`: grid-search mass fits of simulated dual flybys (study 03 §5.3.2, Eqs. 15-16), per model side."""
from neoflyby.io import read_meta, read_parquet, write_artifact
from neoflyby.mass import stage
from neoflyby.runlog import rule_logging
from neoflyby.tours import members

sm = snakemake  # noqa: F821
p = sm.params
fl = p.flyby
with rule_logging(sm.log[0], "mass_estimates"):
    tour = members.reference(read_parquet(sm.input.sequences), read_meta(sm.input.reference)["facts"])
    geo = members.geometry(tour, read_parquet(sm.input.catalog))
    est, summ = stage.estimate_tables(geo, read_parquet(sm.input.isr), read_parquet(sm.input.sensitivity), fl, p.seed,
                                      sm.threads)
    cfg, inputs = {"flyby": dict(fl), "seed": p.seed}, dict(sm.input.items())
    write_artifact(sm.output.estimates, "mass_estimates", est, cfg, inputs, counts={"fits": len(est)})
    write_artifact(sm.output.summary, "mass_summary", summ, cfg, inputs,
                   criterion=f"measurable: RMS relative error over {fl['n_noise_runs']} noise runs <= "
                             f"{fl['measurable_rel_err']}")
