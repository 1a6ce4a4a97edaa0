"""Self-contained HTML report of a run: ``results/report/index.html`` + ``figures/`` + ``tables/``.

Opened from disk without a server: figures are PNG files next to the page
(relative links), tables are inline HTML and CSV copies under ``tables/``.
Every figure and table has a caption naming the model, the parameters
that produced it and the data source (catalogue file and sha256, or live
service and retrieval time, from the artifacts' provenance). Sections for
stages that have not produced artifacts say so instead of being left out.

Figures made here (the others are copied from the stages): the
uncertainty histogram of the a-priori 3-sigma positions at the encounter,
and a synodic-frame plot of a selected flyby (the cheapest feasible CR3BP
impulsive solution, re-propagated from its stored departure state and
impulses, with its halo orbit and the asteroid's synodic track).
"""

from __future__ import annotations

import html
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#1d2330;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.2em} h2{border-bottom:2px solid #d8dde6;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.4em} figure{margin:1em 0;padding:.6em;background:#f7f8fa;border:1px solid #e3e6ec}
figure img{max-width:100%;height:auto;display:block;margin:auto} figcaption{font-size:.9em;color:#3c4657;margin-top:.4em}
table{border-collapse:collapse;font-size:.82em;margin:.5em 0} th,td{border:1px solid #d8dde6;padding:.2em .45em;
text-align:right} th{background:#eef1f5} td:first-child,th:first-child{text-align:left}
.cap{font-size:.9em;color:#3c4657} .missing{color:#8a5a00;background:#fff6e0;padding:.4em .6em;border:1px solid #f0d9a0}
nav ul{columns:2;font-size:.92em} .gallery{display:grid;grid-template-columns:repeat(auto-fill,minmax(250px,1fr));gap:.6em}
.gallery figure{margin:0} code{background:#eef1f5;padding:0 .2em}
table.text td,table.text th{text-align:left;vertical-align:top}
"""


@dataclass
class Page:
    out: Path
    sections: list = field(default_factory=list)
    n_fig: int = 0
    n_tab: int = 0

    def section(self, anchor: str, title: str):
        self.sections.append([anchor, title, []])

    def add(self, html_text: str):
        self.sections[-1][2].append(html_text)

    def text(self, s: str):
        self.add(f"<p>{s}</p>")

    def missing(self, what: str):
        self.add(f'<p class="missing">{html.escape(what)}</p>')

    def figure(self, src: Path, caption: str, name: str | None = None, gallery: bool = False) -> str:
        """Copy a PNG under figures/ and return its <figure> (added to the page unless ``gallery``)."""
        self.n_fig += 1
        dst = self.out / "figures" / (name or src.name)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        rel = dst.relative_to(self.out).as_posix()
        label = "" if gallery else f"Figure {self.n_fig}. "
        h = (f'<figure><a href="{rel}"><img src="{rel}" alt="{html.escape(caption[:80])}" loading="lazy"></a>'
             f"<figcaption>{label}{caption}</figcaption></figure>")
        if not gallery:
            self.add(h)
        return h

    def table(self, df: pd.DataFrame, name: str, caption: str, max_rows: int = 60, floatfmt: str = "{:.4g}",
              css_class: str | None = None):
        """Inline HTML (first ``max_rows`` rows) and the full table as tables/<name>.csv."""
        self.n_tab += 1
        p = self.out / "tables" / f"{name}.csv"
        p.parent.mkdir(parents=True, exist_ok=True)
        df.to_csv(p, index=False)
        shown = df.head(max_rows)
        more = f" Showing {max_rows} of {len(df)} rows." if len(df) > max_rows else ""
        body = shown.to_html(index=False, border=0, na_rep="", float_format=lambda v: floatfmt.format(v),
                             classes=css_class)
        self.add(f'<p class="cap">Table {self.n_tab}. {caption}{more} Full table: '
                 f'<a href="tables/{name}.csv">tables/{name}.csv</a>.</p>{body}')

    def render(self, title: str, intro: str) -> str:
        nav = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t, _ in self.sections)
        body = "".join(f'<h2 id="{a}">{html.escape(t)}</h2>' + "".join(parts) for a, t, parts in self.sections)
        return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
                f"<meta name='viewport' content='width=device-width,initial-scale=1'><style>{CSS}</style></head>"
                f"<body><h1>{html.escape(title)}</h1>{intro}<nav><ul>{nav}</ul></nav>{body}</body></html>")


def source_line(meta: dict) -> str:
    """'catalogue FILE (sha256 ...)' or 'live SERVICE retrieved ...', and the DE421 file, from provenance."""
    inp = meta.get("inputs") or {}
    parts = []
    cat = inp.get("catalog") or {}
    if isinstance(cat, dict) and cat.get("sha256"):
        parts.append(f"catalogue <code>{html.escape(str(cat.get('file', '?')))}</code> "
                     f"(sha256 {cat['sha256'][:16]}&hellip;)")
    for k, v in inp.items():
        if isinstance(v, dict) and v.get("service"):
            parts.append(f"live {html.escape(str(v['service']))} retrieved {html.escape(str(v.get('retrieved', '?')))}")
    de = inp.get("de421") or {}
    if isinstance(de, dict) and de.get("sha256"):
        parts.append(f"planets DE421 <code>{html.escape(str(de.get('file', 'de421.bsp')))}</code> "
                     f"(sha256 {de['sha256'][:16]}&hellip;)")
    return "; ".join(parts) if parts else "source not recorded"


def sigma_histogram(cov: pd.DataFrame, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = cov["sigma3_pos_km"].to_numpy(dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.hist(np.log10(v), bins=40, color="#4c72b0")
    ax.set_xlabel("log10 a-priori 3-sigma position uncertainty at the encounter (km)")
    ax.set_ylabel("encounters")
    ax.axvline(np.log10(100.0), color="k", ls=":", lw=1)
    ax.text(np.log10(100.0), ax.get_ylim()[1] * 0.92, " 100 km", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def selected_flyby(imp: pd.DataFrame, dep: pd.DataFrame, halo_samples: pd.DataFrame, eph: pd.DataFrame, mu: float,
                   length_unit_km: float, path: Path) -> dict | None:
    """Plot the cheapest feasible CR3BP flyby in the synodic frame (EMB-centred, au); returns its row as a dict."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..cr3bp.stage import ND, units
    from ..impulsive.problem import synodic_track
    from ..dynamics import cr3bp

    f = imp[imp["feasible"]]
    if not len(f):
        return None
    r = f.sort_values("dv_total_ms").iloc[0]
    u = units(length_unit_km)
    d = dep[(dep["lpoint"] == r["lpoint"]) & (dep["departure_index"] == r["departure_index"])].iloc[0]
    s = d[ND].to_numpy(dtype=float).copy()
    unit = 1e-3 / u["V_kms"]
    dv1 = np.array([r[f"dv1_syn_{c}_ms"] for c in "xyz"]) * unit
    dv2 = np.array([r[f"dv2_syn_{c}_ms"] for c in "xyz"]) * unit
    tof = r["tof_days"] / u["T_days"]
    s[3:] += dv1
    if r["n_impulses"] == 2 and 0 < r["t_dv2_days"] < r["tof_days"]:
        t2 = r["t_dv2_days"] / u["T_days"]
        A = cr3bp.sample(s, np.linspace(0, t2, 200), mu)
        s2 = A[-1].copy()
        s2[3:] += dv2
        B = cr3bp.sample(s2, np.linspace(0, tof - t2, 400), mu)
        traj = np.vstack([A, B])
    else:
        traj = cr3bp.sample(s, np.linspace(0, tof, 600), mu)
    e = eph[(eph["designation"] == r["designation"]) & (eph["ca_tdb_jd"] == r["ca_tdb_jd"])]
    tt, X, _ = synodic_track(e)
    win = (tt >= r["encounter_tdb_jd"] - 40) & (tt <= r["encounter_tdb_jd"] + 10)
    hs = halo_samples[(halo_samples["lpoint"] == r["lpoint"])]
    hs = hs[hs["family"] == hs["family"].iloc[0]]
    x_emb = 1 - mu
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    ax.plot(hs["x"] - x_emb, hs["y"], color="0.5", lw=1, label=f"{r['lpoint']} halo")
    ax.plot(traj[:, 0] - x_emb, traj[:, 1], color="#c44e52", lw=1.3, label="spacecraft")
    ax.plot(X[win, 0] - x_emb, X[win, 1], color="#4c72b0", lw=1.3, label=f"{r['designation']} (-40/+10 d)")
    ax.plot([0], [0], "o", color="#55a868", ms=5, label="Earth-Moon barycentre")
    ax.plot(traj[-1, 0] - x_emb, traj[-1, 1], "k*", ms=9, label="flyby")
    ax.set_xlabel("x synodic, from the EMB (au)")
    ax.set_ylabel("y synodic (au)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return r.to_dict()


def _bplane_figure(vis: pd.DataFrame, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = vis.sort_values("visible_h", ascending=False).iloc[0][["designation", "lpoint", "case"]]
    c = vis[(vis["designation"] == key["designation"]) & (vis["lpoint"] == key["lpoint"]) & (vis["case"] == key["case"])]
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    t = np.linspace(0, 2 * np.pi, 200)
    lim = 0.0
    for _, r in c.iterrows():
        if r["bplane_sma_3sigma_km"] > 5e3:
            continue
        a, b, ang = r["bplane_sma_3sigma_km"], r["bplane_smi_3sigma_km"], np.radians(r["bplane_angle_deg"])
        x = a * np.cos(t) * np.cos(ang) - b * np.sin(t) * np.sin(ang)
        y = a * np.cos(t) * np.sin(ang) + b * np.sin(t) * np.cos(ang)
        ax.plot(x, y, label=f"{r['strategy']} ({a:.0f} x {b:.0f} km)")
        lim = max(lim, a)
    ax.set_aspect("equal")
    ax.set_xlim(-1.1 * lim, 1.1 * lim)
    ax.set_ylim(-1.1 * lim, 1.1 * lim)
    ax.set_xlabel("B . T (km)")
    ax.set_ylabel("B . R (km)")
    ax.set_title(f"{key['designation']} from {key['lpoint']} ({key['case']}); strategies with 3-sigma < 5,000 km",
                 fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _fmt_json(d) -> str:
    return "<pre>" + html.escape(json.dumps(d, indent=1, default=str)) + "</pre>"


def build(out: Path, inp: dict, cfg: dict) -> dict:
    """Write the report into ``out`` (a fresh directory). ``inp``: name -> path of the run's artifacts (missing
    names are reported as 'not built'); ``cfg``: the run's config. Returns counts."""
    from ..io import read_meta, read_parquet

    page = Page(out)
    meta_cat = read_meta(inp["catalog"]) if "catalog" in inp else {}
    src = source_line(meta_cat)
    counts = meta_cat.get("counts", {})

    # --- reproduction -------------------------------------------------------------------------------------------
    from . import reproduction

    page.section("reproduction", "Reproduction: the studies' headline numbers beside this run's")
    rep = reproduction.table(inp, cfg, reproduction.load_spec(Path(inp["reproduction_spec"]))
                             if "reproduction_spec" in inp else None)
    page.table(rep, "reproduction", "Every headline number of the three studies (../shared/methods/), the study's "
               "value, this run's value computed from its artifacts, and the status: <em>agrees</em> within the "
               "row's tolerance (workflow/report/reproduction.yaml), <em>differs</em>, <em>compare</em> (a range "
               "or statement to read against ours) or <em>not built</em>. <em>finding</em> is the diagnosed cause "
               "of a difference, measured on the main configuration over the whole catalogue (in a smaller run "
               "its numbers are not this run's), and <em>diagnosis</em> the command or artifact that shows it. "
               f"Status counts: {rep['status'].value_counts().to_dict()}.", max_rows=100, css_class="text")

    # --- data ---------------------------------------------------------------------------------------------------
    page.section("data", "Data: catalogue, encounters, targets, uncertainties")
    if "targets" in inp:
        ca = read_parquet(inp["close_approaches"])
        tg = read_parquet(inp["targets"])
        t = cfg.get("targets", {})
        page.table(pd.DataFrame([
            {"quantity": "catalogue orbits kept", "value": counts.get("kept")},
            {"quantity": "catalogue records skipped", "value": counts.get("skipped")},
            {"quantity": f"Earth encounters < {cfg['close_approaches']['dist_max_au']} au in the window",
             "value": len(ca)},
            {"quantity": f"target encounters (H <= {t.get('h_max')})", "value": len(tg)},
            {"quantity": "target asteroids", "value": tg["designation"].nunique()}]), "data_counts",
            f"Ingest counts. Window {cfg['window']['start_utc']} to {cfg['window']['end_utc']}; {src}.")
    else:
        page.missing("Ingest artifacts not built.")
    if "covariances" in inp:
        cov = read_parquet(inp["covariances"])
        p = out / "figures" / "sigma3_histogram.png"
        p.parent.mkdir(parents=True, exist_ok=True)
        sigma_histogram(cov, p)
        page.n_fig += 1
        page.add(f'<figure><img src="figures/{p.name}" alt="uncertainty histogram"><figcaption>Figure {page.n_fig}. '
                 f"A-priori 3-sigma position uncertainty at the Earth encounter for {len(cov)} target encounters "
                 f"(model <code>{html.escape(str(cov['source'].iloc[0]))}</code>: simulated astrometry over the "
                 f"observed arc with the catalogue r.m.s., mapped through the STM); median "
                 f"{np.median(cov['sigma3_pos_km']):.0f} km. {src}.</figcaption></figure>")

    # --- three-body ---------------------------------------------------------------------------------------------
    page.section("cr3bp", "Halo orbits, departures and manifolds (Sun-EMB CR3BP)")
    if "halo" in inp:
        h = read_parquet(inp["halo"])
        cols = [c for c in ["lpoint", "family", "period_days", "extent_x_km", "extent_y_km", "extent_z_km", "jacobi",
                            "stability_index", "closure_err"] if c in h.columns]
        page.table(h[cols], "halo", f"Corrected halo orbits (mu = {cfg['cr3bp']['mu']}, target extents "
                                    f"{cfg['halo']['extents_km']} km, family {cfg['halo']['family']}).")
        if "manifolds_png" in inp:
            page.figure(Path(inp["manifolds_png"]), f"Approximated unstable manifolds: {cfg['manifolds']['dv_ms']} m/s "
                        f"along the unstable direction at {cfg['departures']['n_points']} departure points per halo, "
                        f"{cfg['manifolds']['duration_days']} days, synodic frame. CR3BP, DE421 GMs.")
    else:
        page.missing("Three-body stage not built.")

    # --- pruning ------------------------------------------------------------------------------------------------
    page.section("prune", "Pruning")
    if "candidates" in inp:
        c = read_parquet(inp["candidates"])
        g = c.groupby("lpoint").agg(rows=("designation", "size"), asteroids=("designation", "nunique"),
                                    encounters=("ca_tdb_jd", "nunique")).reset_index()
        page.table(g, "prune_counts", f"Candidates within {cfg['prune']['threshold_au']} au of a manifold, by "
                                      f"L-point (rows are (encounter, departure point) pairs). {src}.")
    else:
        page.missing("Pruning not built.")

    # --- impulsive ----------------------------------------------------------------------------------------------
    page.section("impulsive", "Impulsive flyby catalogue (CR3BP and ephemeris model)")
    ip = cfg.get("impulsive", {})
    em = cfg.get("ephemeris_model", {})
    param = (f"dV <= {ip.get('dv_max_ms')} m/s, TOF <= {ip.get('tof_max_days')} d, re-propagated miss < "
             f"{ip.get('miss_max_km')} km; ephemeris model bodies {em.get('bodies')}, GR {em.get('gr')}")
    if "imp_cr3bp" in inp:
        cr = read_parquet(inp["imp_cr3bp"])
        ep = read_parquet(inp["imp_ephemeris"])
        if "dep" in inp and "halo_samples" in inp and "ephemerides" in inp:
            p = out / "figures" / "selected_flyby.png"
            row = selected_flyby(cr, read_parquet(inp["dep"]), read_parquet(inp["halo_samples"]),
                                 read_parquet(inp["ephemerides"]), cfg["cr3bp"]["mu"], cfg["cr3bp"]["length_unit_km"], p)
            if row is not None:
                page.n_fig += 1
                page.add(f'<figure><img src="figures/{p.name}" alt="selected flyby"><figcaption>Figure {page.n_fig}. '
                         f"Selected flyby (cheapest feasible CR3BP solution): {html.escape(str(row['designation']))} "
                         f"from {row['lpoint']} departure point {row['departure_index']}, dV "
                         f"{row['dv_total_ms']:.2f} m/s, TOF {row['tof_days']:.1f} d, flyby speed "
                         f"{row['v_flyby_kms']:.2f} km/s, encounter {html.escape(str(row['encounter_utc']))}; synodic "
                         f"frame centred on the EMB, re-propagated from the stored impulses. {param}. {src}."
                         f"</figcaption></figure>")
        if "per_asteroid" in inp:
            pa = pd.read_csv(inp["per_asteroid"])
            page.table(pa, "catalogue_per_asteroid", f"Reachable asteroids per L-point and model: encounter, H, dV, "
                                                     f"TOF and flyby-speed ranges, halo points. {param}. {src}.",
                       max_rows=80)
        for key, cap in (("per_year_png", "Reachable asteroids per encounter year from L1 and L2, both models."),
                         ("cum_dv_png", "Cumulative reachable asteroids versus dV budget."),
                         ("cum_tof_png", "Cumulative reachable asteroids versus TOF."),
                         ("dv_diff_png", "dV(ephemeris) - dV(CR3BP) for the rows feasible in both models.")):
            if key in inp:
                page.figure(Path(inp[key]), f"{cap} {param}. {src}.")
        if "likelihood" in inp:
            lk = pd.read_csv(inp["likelihood"])
            page.table(lk[lk["start_year"] == -1] if "start_year" in lk else lk, "likelihood",
                       "Yearly flyby likelihood for a uniformly random halo phase, windows of 1-3 years "
                       "(all start years pooled; per-start-year rows in the CSV of the catalogue stage).")
        if "agreement" in inp:
            page.add("<p class='cap'>CR3BP versus ephemeris-model agreement (dV and TOF differences, m/s and days):</p>"
                     + _fmt_json(json.loads(Path(inp["agreement"]).read_text())))
        if "polar" in inp:
            pngs = sorted(Path(inp["polar"]).glob("*.png"))
            page.add(f"<h3>dV/TOF maps along the halo, per asteroid ({len(pngs)})</h3>")
            page.text("Polar maps: angle = departure point along the halo, radius = dV; colour = TOF. " + param + ".")
            page.add('<div class="gallery">' + "".join(
                page.figure(pth, html.escape(pth.stem.replace("_", " ")), name=f"polar/{pth.name}", gallery=True)
                for pth in pngs) + "</div>")
        page.text(f"Feasible rows: CR3BP {int(cr['feasible'].sum())} of {len(cr)}, ephemeris model "
                  f"{int(ep['feasible'].sum()) if len(ep) else 0} of {len(ep)}.")
    else:
        page.missing("Impulsive stage not built.")

    # --- refinement ---------------------------------------------------------------------------------------------
    page.section("refine", "Thrusting models: intermediate, quasi-impulsive, low thrust")
    rf, lt = cfg.get("refine", {}), cfg.get("low_thrust", {})
    tparam = (f"intermediate: <= {rf.get('impulse_cap_ms')} m/s every {rf.get('spacing_min')} min; quasi-impulsive: "
              f"{rf.get('arc_min')}-min arcs of {rf.get('thrust_max_mn')} mN, Isp {rf.get('isp_s')} s; low thrust: "
              f"{lt.get('thrust_max_un')} uN, Isp {lt.get('isp_s')} s, propellant for {lt.get('dv_budget_ms')} m/s on "
              f"{lt.get('mass_kg')} kg")
    if "comparisons" in inp:
        comp = pd.read_csv(inp["comparisons"])
        page.table(comp, "refine_comparisons", f"Comparison of the thrusting models with the impulsive solutions "
                                               f"(differences: refined minus reference). {tparam}. {src}.")
        if "lt_facts" in inp:
            page.add("<p class='cap'>Low-thrust facts (suboptimal failures with an impulsive solution, cases "
                     "recovered by linearly varying directions, bang-bang share, IPOPT effort):</p>"
                     + _fmt_json(json.loads(Path(inp["lt_facts"]).read_text())))
        if "refine_figures" in inp:
            pngs = sorted(Path(inp["refine_figures"]).glob("*.png"))
            page.add(f"<h3>dV and TOF along the halo per asteroid and thrusting model ({len(pngs)})</h3>")
            page.add('<div class="gallery">' + "".join(
                page.figure(pth, html.escape(pth.stem.replace("_", " ")), name=f"refine/{pth.name}", gallery=True)
                for pth in pngs) + "</div>")
    else:
        page.missing("Refinement stage not built.")

    # --- navigation ---------------------------------------------------------------------------------------------
    page.section("navigation", "Navigation and guidance: ground campaign, B-plane accuracy, feasibility")
    nv = cfg.get("navigation", {})
    nparam = (f"navigation model bodies {nv.get('bodies')}, V_lim {nv.get('vlim')}, dV budget {nv.get('dv_budget_ms')} "
              f"m/s, {nv.get('runs')} runs per case and strategy (seed {nv.get('seed')}), initial errors "
              f"{nv.get('initial_pos_3sigma_km')} km / {nv.get('initial_vel_3sigma_kms')} km/s (3-sigma)")
    if "ground" in inp and "montecarlo" in inp:
        gcamp = read_parquet(inp["ground"])
        gcols = [c for c in ("designation", "lpoint", "observable", "arc_before_days", "arc_after_days",
                             "sigma3_before_km", "sigma3_after_km", "n_campaign_obs") if c in gcamp.columns]
        page.table(gcamp[gcols], "ground_campaign", f"Ground-based campaign before departure: ten nightly 0.388\" "
                   f"(3-sigma) astrometric observations in the last window with V <= {nv.get('ground', {}).get('v_max')} "
                   f"and elongation >= {nv.get('ground', {}).get('min_elongation_deg')} deg; 3-sigma position "
                   f"uncertainty at the flyby before and after. {src}.")
        m = read_parquet(inp["montecarlo"])
        vis = m[m["visible"].astype(bool)] if len(m) else m
        if len(vis):
            piv = vis.pivot_table(index=["designation", "lpoint", "case"], columns="strategy",
                                  values="bplane_sma_3sigma_km").reset_index()
            page.table(piv, "bplane_per_strategy", f"B-plane 3-sigma semi-major axis (km) per analysed case and "
                       f"guidance strategy. {nparam}. {src}.", max_rows=80)
            cols = [c for c in ("designation", "lpoint", "case", "strategy", "bplane_sma_3sigma_km",
                                "bplane_smi_3sigma_km", "miss_p997_km", "tcm1_dv_median_ms", "tcm2_dv_median_ms",
                                "over_budget_share", "rel_err_tcm2_3sigma_km", "visible_h") if c in vis.columns]
            page.table(vis[cols], "montecarlo", f"Monte Carlo statistics per case and strategy. {nparam}.",
                       max_rows=40)
            p = out / "figures" / "bplane_ellipses.png"
            _bplane_figure(vis, p)
            page.n_fig += 1
            page.add(f'<figure><img src="figures/{p.name}" alt="B-plane ellipses"><figcaption>Figure {page.n_fig}. '
                     f"B-plane 3-sigma error ellipses of the best-covered case (most hours of visibility) for every "
                     f"strategy; linear Monte Carlo on the navigation model's STMs. {nparam}. {src}."
                     f"</figcaption></figure>")
        if "scenarios" in inp:
            sc = read_parquet(inp["scenarios"])
            if len(sc):
                cnt = sc.pivot_table(index="scenario", columns="outcome", values="designation", aggfunc="count",
                                     fill_value=0).reset_index()
                page.table(cnt, "scenario_outcomes", f"Accurate flybys (B-plane 3-sigma semi-major axis < "
                           f"{nv.get('accurate_km')} km with at most {nv.get('max_over_budget_share')} of the runs over "
                           f"the dV budget, two-TCM strategy, {nv.get('scenarios', {}).get('runs')} runs) "
                           f"per scenario: from the min-dV point, the max-dV point, both ('all'), neither, not visible "
                           f"{nv.get('min_visible_h')} h before the flyby, or too large an a priori uncertainty.")
    else:
        page.missing("Navigation stage not built.")

    from . import tours as report_tours

    report_tours.section(page, inp, cfg, src)
    shutil.rmtree(out / "_work", ignore_errors=True)

    intro = (f"<p>neoflyby run report. Data: {src}. Package {html.escape(str(meta_cat.get('package_version', '?')))}"
             f"; catalogue config sha256 {html.escape(str(meta_cat.get('config_sha256', '?'))[:16])}&hellip;. "
             f"Every table is also a CSV under <code>tables/</code>; click a figure for full size.</p>")
    (out / "index.html").write_text(page.render("neoflyby: NEA flybys from Sun-Earth L1/L2", intro))
    return {"figures": page.n_fig, "tables": page.n_tab}
