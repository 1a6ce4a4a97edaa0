# neoflyby - main workflow. Stages live in workflow/rules/<stage>.smk.
from neoflyby import _cpu_kernels
from neoflyby.config import validate_config
from neoflyby.ingest.mpc import check_catalog_select

# every job inherits the environment: the same BLAS and numpy SIMD kernels on every AVX2/AVX-512 x86 CPU
# (neoflyby._cpu_kernels; this process may have loaded numpy already, the jobs load it after this)
_cpu_kernels.pin()


configfile: "config/config.yaml"


# stop at start-up with a message naming every bad key (unknown keys, wrong types)
validate_config(config)
check_catalog_select(config)


include: "workflow/rules/common.smk"
include: "workflow/rules/gather.smk"
include: "workflow/rules/ingest.smk"
include: "workflow/rules/cr3bp.smk"
include: "workflow/rules/prune.smk"
include: "workflow/rules/impulsive.smk"
include: "workflow/rules/flyby_catalogue.smk"
include: "workflow/rules/refine.smk"
include: "workflow/rules/navigation.smk"
include: "workflow/rules/tours.smk"
include: "workflow/rules/mass.smk"
include: "workflow/rules/report.smk"


rule all:
    localrule: True
    input:
        rules.covariances.output,
        rules.ephemerides.output,
        rules.prune.output,
        rules.flyby_catalogue.output,
        rules.refine_summary.output,
        rules.report.output,
        rules.montecarlo.output,
        rules.nav_scenarios.output,
        # study 03 (scope.tours, scope.mass: off in a named-target run, neoflyby target)
        *([rules.initial_orbits.output, rules.sequences.output, rules.approach.output, rules.reference_tour.output]
          if config["scope"]["tours"] else []),
        *([rules.lidar.output, rules.mass_sensitivity.output, rules.mass_estimates.output]
          if config["scope"]["mass"] else []),
    default_target: True
