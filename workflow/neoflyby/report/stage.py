"""Self-contained HTML report of a run: ``results/report/index.html`` + ``figures/`` + ``tables/``.

Opened from disk without a server: figures are PNG files next to the page
(relative links), tables are inline HTML and CSV copies under ``tables/``.
Every figure and table has a caption (templates in
``workflow/neoflyby/data/captions.yaml``) naming the model, the parameters that
produced it and the data source (catalogue file and sha256, or live service
and retrieval time, from the artifacts' provenance). Sections follow the
pipeline's stages (:data:`SECTIONS`: one builder each, in
:mod:`.sections` and :mod:`.tours`); a stage that has not produced its
artifacts is named instead of being left out. This page is the project's
one report (the rules declare no Snakemake ``report()`` outputs).
"""

from __future__ import annotations

import html
import shutil
from pathlib import Path

from . import sections, tours
from .page import Page, source_line
from . import browse
from ..io import read_meta, read_parquet
from ..environment import flatten
from . import changes

# the page's sections, in pipeline order (reproduction first: the studies' numbers beside this run's)
SECTIONS = (sections.reproduction, sections.data, sections.cr3bp, sections.prune, sections.impulsive,
            sections.refine, sections.navigation, tours.tours, tours.mass)


def empty_run_reason(inp: dict, cfg: dict) -> str | None:
    """Why the run has no flyby to show, naming the configuration keys to change, or None when it has one. The
    DAG's one behaviour for an empty population (no encounter, no candidate, no design within the budget): every
    stage writes its tables with their columns and no rows, and the report says this at its top."""
    def rows(name):
        return len(read_parquet(inp[name])) if name in inp and Path(inp[name]).exists() else None

    w = cfg["window"]
    if rows("targets") == 0:
        return (f"no Earth encounter closer than {cfg['close_approaches']['dist_max_au']:g} au "
                f"(close_approaches.dist_max_au) between {w['start_utc']} and {w['end_utc']} (window.start_utc, "
                f"window.end_utc) of an asteroid with H <= {cfg['targets']['h_max']:g} (targets.h_max): widen the "
                f"window or raise those limits")
    if rows("candidates") == 0:
        return (f"no target encounter passes within {cfg['prune']['threshold_au']:g} au (prune.threshold_au) of "
                f"a halo's unstable manifold: raise prune.threshold_au or widen the window")
    feasible = [int(read_parquet(inp[n])["feasible"].sum()) for n in ("impulsive_cr3bp", "impulsive_ephemeris")
                if n in inp and Path(inp[n]).exists()]
    if feasible and not any(feasible):
        imp = cfg["impulsive"]
        return (f"no impulsive design within {imp['dv_max_ms']:g} m/s (impulsive.dv_max_ms) and "
                f"{imp['tof_max_days']:g} days (impulsive.tof_max_days) in either model")
    return None


def build(out: Path, inp: dict, cfg: dict) -> dict:
    """Write the report into ``out`` (a fresh directory). ``inp``: artifact registry name -> path of the run's
    artifacts (missing names are reported as not built) and ``reproduction_spec``; ``cfg``: the run's config.
    Returns counts of figures and tables."""
    meta_cat = read_meta(inp["catalog"]) if "catalog" in inp else {}
    page = Page(out, cfg=cfg, src=source_line(meta_cat))
    page.empty = empty_run_reason(inp, cfg)
    for builder in SECTIONS:
        if builder is sections.data:
            builder(page, inp, meta_cat.get("counts", {}))
        else:
            builder(page, inp)
    shutil.rmtree(page.work, ignore_errors=True)
    intro = (f"<p>neoflyby run report. Data: {page.src}. Package "
             f"{html.escape(str(meta_cat.get('package_version', '?')))}; catalogue config sha256 "
             f"{html.escape(str(meta_cat.get('config_sha256', '?'))[:16])}&hellip;. "
             f"Every table is also a CSV under <code>tables/</code>; click a figure for full size.</p>")
    env = meta_cat.get("environment")
    if env:
        intro += ("<p>Computed with " + html.escape(", ".join(f"{k} {v}" for k, v in flatten(env).items()
                                                             if v is not None)) + " (the catalogue artifact's "
                  "environment; <code>neoflyby diff</code> names any difference between two runs).</p>")
    if page.empty:
        intro += (f'<p class="missing"><b>This run has no flyby:</b> {html.escape(page.empty)}. Its tables are '
                  f'written with their columns and no rows; the sections below say what each stage had.</p>')

    b = {"catalogue_rows": 0, "asteroid_pages": 0}
    if "impulsive_cr3bp" in inp:
        b = browse.write(out, Path(inp["impulsive_cr3bp"]).parents[1], inp, cfg, page.src)
    rc = cfg.get("report") or {}
    if rc.get("compare_with") and "impulsive_cr3bp" in inp:
        body, c = changes.build(Path(inp["impulsive_cr3bp"]).parents[1], rc["compare_with"],
                                rc.get("compare_tolerances") or None)
        (out / "changes.html").write_text(browse._page("What changed since the previous run", body))
        b.update(changes_compared=c["compared"], changes_differ=c["differ"])
        intro += (f"<p><b><a href='changes.html'>What changed</a></b> since <code>{html.escape(str(rc['compare_with']))}"
                  f"</code>: {c['differ']} of {c['compared']} artifacts differ.</p>")
    intro += (f"<p><b><a href='catalogue.html'>Flyby catalogue</a></b>: the {b['catalogue_rows']} feasible designs "
              f"as a sortable, filterable table, and a page per asteroid ({b['asteroid_pages']}) with its options, "
              f"interactive trajectories and navigation.</p>")
    (out / "index.html").write_text(page.render("neoflyby: NEA flybys from Sun-Earth L1/L2", intro))
    unused = sorted(set(page.captions) - set(page.used))
    return {"figures": page.n_fig, "tables": page.n_tab, "captions": len(page.used),
            "caption_templates": len(page.captions), "unused_captions": unused, **b}
