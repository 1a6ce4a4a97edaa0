"""The browsable part of the report: a sortable, filterable flyby catalogue and one page per asteroid.

Written into the report folder next to ``index.html`` (everything opens from disk, no server, no network):

* ``catalogue.html`` — every feasible design of the run (:func:`neoflyby.flyby_catalogue.view.flyby_rows`):
  asteroid, encounter, L-point, departure point, model, dV, TOF, flyby speed, quasi-impulsive and low-thrust
  dV, navigation class; click a header to sort, type or pick to filter (``assets/catalogue.js``, plain
  JavaScript); each asteroid links to its page;
* ``asteroids/<slug>.html`` — what the run knows about one asteroid: its encounters, the options per
  L-point and departure point, dV per departure for impulsive / quasi-impulsive / low thrust, the cheapest
  trajectory of each L-point in the synodic Sun-EMB frame (CR3BP design, with the halo orbit and the
  asteroid's track) and in heliocentric ECLIPJ2000 (ephemeris-model design, re-propagated in the n-body
  model), the navigation B-plane 3-sigma ellipses and TCM timing, and the ground campaign;
* ``assets/plotly.min.js`` — the plotting library's own bundle, written once; the figures are Plotly
  (interactive: zoom, pan, hover, legend toggles) and load it by a relative path, so no CDN is asked.

Units as in the artifacts: dV m/s, TOF days, speeds km/s; the synodic figure in km from the Earth-Moon
barycentre (x from the Sun through the EMB), the inertial one in au (heliocentric ECLIPJ2000); epochs TDB.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import AU_KM
from ..flyby_problem import CR3BP, EPHEMERIS, FlybyProblem, synodic_track
from .page import CSS
from .. import timescales as ts
from ..dynamics.cr3bp import units
from ..ephem.de421 import helio_ecl_state
from ..flyby_catalogue import view
from ..flyby_catalogue.view import KEY
from ..io import read_parquet

CAT_COLS = [("designation", "asteroid", "text"), ("encounter_utc", "encounter (UTC)", "text"),
            ("lpoint", "L-point", "text"), ("departure_index", "departure", "num"), ("model", "model", "text"),
            ("dv_ms", "dV (m/s)", "num"), ("tof_days", "TOF (d)", "num"), ("v_flyby_kms", "flyby speed (km/s)", "num"),
            ("quasi_impulsive_dv_ms", "quasi-impulsive dV (m/s)", "num"), ("low_thrust_dv_ms", "low-thrust dV (m/s)", "num"),
            ("navigation", "navigation", "text")]

BROWSE_CSS = CSS + """
.filters{display:flex;flex-wrap:wrap;gap:.6em;align-items:end;margin:.8em 0;font-size:.9em}
.filters label{display:flex;flex-direction:column} .filters input,.filters select{font-size:1em;padding:.15em}
th.sortable{cursor:pointer;user-select:none} th.sortable:after{content:" \\2195";color:#9aa3b2}
th.asc:after{content:" \\2191";color:#1d2330} th.desc:after{content:" \\2193";color:#1d2330}
.plot{width:100%;height:460px;border:1px solid #e3e6ec;margin:.6em 0}
.facts td,.facts th{text-align:left}
"""

CATALOGUE_JS = r"""
(function(){
  var table = document.getElementById('catalogue');
  var body = table.tBodies[0];
  var rows = Array.prototype.slice.call(body.rows);
  var heads = table.tHead.rows[0].cells;
  var state = {col: -1, dir: 1};
  function val(r, c){ var t = r.cells[c]; var v = t.getAttribute('data-v'); return v === null ? t.textContent : v; }
  function sortBy(c){
    var num = heads[c].getAttribute('data-type') === 'num';
    state.dir = (state.col === c) ? -state.dir : 1; state.col = c;
    rows.sort(function(a, b){
      var x = val(a, c), y = val(b, c);
      if (num){ x = x === '' ? Infinity : parseFloat(x); y = y === '' ? Infinity : parseFloat(y); return (x - y) * state.dir; }
      return x.localeCompare(y) * state.dir;
    });
    rows.forEach(function(r){ body.appendChild(r); });
    for (var k = 0; k < heads.length; k++){ heads[k].classList.remove('asc', 'desc'); }
    heads[c].classList.add(state.dir > 0 ? 'asc' : 'desc');
  }
  for (var k = 0; k < heads.length; k++){ (function(c){ heads[c].addEventListener('click', function(){ sortBy(c); }); })(k); }
  var f = {q: document.getElementById('f-text'), l: document.getElementById('f-lpoint'), y: document.getElementById('f-year'),
           d: document.getElementById('f-dv'), m: document.getElementById('f-model'), n: document.getElementById('f-nav')};
  var count = document.getElementById('f-count');
  function apply(){
    var q = f.q.value.trim().toLowerCase(), l = f.l.value, y = f.y.value, d = parseFloat(f.d.value), m = f.m.value, n = f.n.value;
    var shown = 0;
    rows.forEach(function(r){
      var ok = (!q || r.getAttribute('data-asteroid').toLowerCase().indexOf(q) >= 0) &&
               (!l || r.getAttribute('data-lpoint') === l) && (!y || r.getAttribute('data-year') === y) &&
               (isNaN(d) || parseFloat(r.getAttribute('data-dv')) <= d) && (!m || r.getAttribute('data-model') === m) &&
               (!n || r.getAttribute('data-nav') === n);
      r.style.display = ok ? '' : 'none'; if (ok) shown++;
    });
    count.textContent = shown + ' of ' + rows.length + ' designs';
  }
  ['input', 'change'].forEach(function(ev){ for (var k in f){ f[k].addEventListener(ev, apply); } });
  apply();
})();
"""


def slug(designation: str) -> str:
    """File name of an asteroid's page: ``(99942) Apophis`` -> ``99942-apophis``."""
    s = re.sub(r"[^0-9A-Za-z]+", "-", str(designation)).strip("-").lower()
    return s or "asteroid"


def _fmt(v, kind: str) -> tuple[str, str]:
    """(shown text, sort value) of a cell; ``kind`` text, or num / numN (N decimals, default 1)."""
    if v is None or v is pd.NA or (isinstance(v, (float, np.floating)) and not np.isfinite(v)):
        return "-", ""
    if kind.startswith("num") and isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
        nd = int(kind[3:]) if len(kind) > 3 else 1
        return (f"{v:.{nd}f}" if isinstance(v, (float, np.floating)) else str(v)), repr(float(v))
    return html.escape(str(v)), html.escape(str(v))


def _page(title: str, body: str, depth: int = 0, plotly: bool = False) -> str:
    up = "../" * depth
    script = f"<script src='{up}assets/plotly.min.js'></script>" if plotly else ""
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<meta name='viewport' content='width=device-width,initial-scale=1'><style>{BROWSE_CSS}</style>{script}"
            f"</head><body><p><a href='{up}index.html'>report</a> &middot; <a href='{up}catalogue.html'>flyby catalogue"
            f"</a></p><h1>{html.escape(title)}</h1>{body}</body></html>")


def write_assets(out: Path) -> None:
    import plotly.offline

    a = out / "assets"
    a.mkdir(parents=True, exist_ok=True)
    (a / "plotly.min.js").write_text(plotly.offline.get_plotlyjs(), encoding="utf-8")
    (a / "catalogue.js").write_text(CATALOGUE_JS)


def catalogue_html(df: pd.DataFrame, src: str) -> str:
    heads = "".join(f"<th class='sortable' data-type='{k}'>{html.escape(h)}</th>" for _, h, k in CAT_COLS)
    trs = []
    for r in df.itertuples(index=False):
        d = r._asdict()
        cells = []
        for c, _, k in CAT_COLS:
            text, v = _fmt(d[c], k)
            if c == "designation":
                text = f"<a href='asteroids/{slug(d[c])}.html'>{text}</a>"
            cells.append(f"<td data-v='{v}'>{text}</td>")
        trs.append(f"<tr data-asteroid='{html.escape(str(d['designation']))}' data-lpoint='{d['lpoint']}' "
                   f"data-year='{d['year']}' data-dv='{d['dv_ms']:.6f}' data-model='{d['model']}' "
                   f"data-nav='{html.escape(str(d['navigation']))}'>{''.join(cells)}</tr>")
    years = sorted(df["year"].unique()) if len(df) else []
    navs = sorted(df["navigation"].unique()) if len(df) else []
    opt = lambda vals: "<option value=''>all</option>" + "".join(f"<option>{html.escape(str(v))}</option>" for v in vals)
    filters = (f"<div class='filters'><label>asteroid<input id='f-text' type='search' placeholder='name or number'>"
               f"</label><label>L-point<select id='f-lpoint'>{opt(['L1', 'L2'])}</select></label>"
               f"<label>encounter year<select id='f-year'>{opt(years)}</select></label>"
               f"<label>dV at most (m/s)<input id='f-dv' type='number' min='0' step='1'></label>"
               f"<label>model<select id='f-model'>{opt(['cr3bp', 'ephemeris'])}</select></label>"
               f"<label>navigation<select id='f-nav'>{opt(navs)}</select></label><span id='f-count'></span></div>")
    body = (f"<p class='cap'>Every feasible flyby design of the run, CR3BP and ephemeris model ({len(df)} rows, "
            f"{df['designation'].nunique() if len(df) else 0} asteroids). dV: total impulsive; quasi-impulsive and "
            f"low-thrust: the refinements of the same design (- where none was found or run); navigation: the "
            f"two-TCM Monte Carlo class of that departure (study 02), 'not simulated' between the cheapest and the "
            f"dearest departure. Click a header to sort; the filters combine. Data: {src}.</p>{filters}"
            f"<table id='catalogue'><thead><tr>{heads}</tr></thead><tbody>{''.join(trs)}</tbody></table>"
            f"<script src='assets/catalogue.js'></script>")
    return _page("Flyby catalogue", body)


# ------------------------------------------------------------------------------------------------ per asteroid
def _plot(div_id: str, fig) -> str:
    return fig.to_html(include_plotlyjs=False, full_html=False, div_id=div_id,
                       default_height="460px", config={"displaylogo": False, "responsive": True})


def _dv_figure(rows: pd.DataFrame):
    import plotly.graph_objects as go

    fig = go.Figure()
    series = [("dv_ms", "impulsive"), ("quasi_impulsive_dv_ms", "quasi-impulsive"), ("low_thrust_dv_ms", "low thrust")]
    for (lp, model), g in rows.groupby(["lpoint", "model"]):
        g = g.sort_values("departure_index")
        for col, name in series:
            if g[col].notna().any():
                fig.add_trace(go.Scatter(x=g["departure_index"], y=g[col], mode="lines+markers",
                                         name=f"{lp} {model} {name}",
                                         hovertemplate="departure %{x}<br>%{y:.1f} m/s<extra>%{fullData.name}</extra>"))
    fig.update_layout(xaxis_title="departure point", yaxis_title="total dV (m/s)", margin=dict(l=50, r=10, t=30, b=40),
                      legend=dict(font=dict(size=10)))
    return fig


def cr3bp_path(r, dep: pd.Series, mu: float, u: dict, n: int = 200) -> np.ndarray:
    """Synodic (nd) positions of a stored CR3BP impulsive design flown by :meth:`FlybyProblem.fly`."""
    return FlybyProblem.from_row(r, CR3BP, dep, None, mu, u["L_km"]).path(n)[:, :3]


def ephemeris_path(r, bodies, gr: bool, n: int = 80) -> np.ndarray:
    """Heliocentric ECLIPJ2000 positions (km) of a stored ephemeris-model design flown by
    :meth:`FlybyProblem.fly` in the n-body model of ``bodies`` (names) and ``gr``."""
    return FlybyProblem.from_row(r, EPHEMERIS, None, None, np.nan, np.nan, bodies, gr).path(n)[:, :3]


def _ellipse(a: float, b: float, ang_deg: float, n: int = 120):
    t = np.linspace(0, 2 * np.pi, n)
    c, s = np.cos(np.radians(ang_deg)), np.sin(np.radians(ang_deg))
    x, y = a * np.cos(t), b * np.sin(t)
    return x * c - y * s, x * s + y * c


class Context:
    """What the per-asteroid pages share: the run's tables and models (read once)."""

    def __init__(self, results: Path, inp: dict, cfg: dict):
        def rd(name):
            return read_parquet(inp[name]) if name in inp and Path(inp[name]).is_file() else None

        self.cr = rd("impulsive_cr3bp")
        self.ep = rd("impulsive_ephemeris")
        self.dep = rd("departures")
        self.halo = rd("halo_samples")
        self.eph = rd("ephemerides")
        self.targets = rd("targets")
        self.mc = rd("navigation_baseline")
        self.ground = rd("ground_campaign")
        cr = cfg.get("cr3bp", {})
        self.mu = cr.get("mu")
        self.u = units(cr["length_unit_km"]) if cr.get("length_unit_km") else None
        em = cfg.get("ephemeris_model", {})
        self.bodies, self.gr = em.get("bodies"), bool(em.get("gr", True))


def _cheapest(rows: pd.DataFrame, table: pd.DataFrame | None, lp: str, model: str):
    """(catalogue row, design row of ``table``) of the cheapest ``model`` design from L-point ``lp``, the design
    found by the full key (asteroid, encounter, L-point, departure point); None when there is none."""
    g = rows[(rows["lpoint"] == lp) & (rows["model"] == model)]
    if table is None or not len(g):
        return None
    best = g.loc[g["dv_ms"].idxmin()]
    m = table["feasible"].astype(bool) & (np.abs(table["ca_tdb_jd"] - best["ca_tdb_jd"]) < 1e-6)
    for k in KEY:
        if k != "ca_tdb_jd":
            m &= table[k] == best[k]
    return (best, table[m].iloc[0]) if m.any() else None


def _encounter_eph(cx: "Context", des: str, ca_tdb_jd: float) -> pd.DataFrame:
    """The run's ephemeris block of one encounter (empty when the run has none)."""
    if cx.eph is None:
        return pd.DataFrame()
    return cx.eph[(cx.eph["designation"] == des) & (np.abs(cx.eph["ca_tdb_jd"] - ca_tdb_jd) < 1e-6)]


def _synodic_figure(des: str, rows: pd.DataFrame, cx: Context):
    import plotly.graph_objects as go

    if cx.cr is None or cx.dep is None or cx.mu is None:
        return None
    fig = go.Figure()
    L = cx.u["L_km"]
    x_emb = 1.0 - cx.mu
    ext = []                                # the spacecraft paths and halos set the initial view
    for lp in sorted(rows["lpoint"].unique()):
        hit = _cheapest(rows, cx.cr, lp, "cr3bp")
        if hit is None:
            continue
        best, r = hit
        d = cx.dep[(cx.dep["lpoint"] == lp) & (cx.dep["departure_index"] == best["departure_index"])]
        if not len(d):
            continue
        P = cr3bp_path(r, d.iloc[0], cx.mu, cx.u)
        ext.append(np.column_stack([(P[:, 0] - x_emb) * L, P[:, 1] * L]))
        fig.add_trace(go.Scatter(x=(P[:, 0] - x_emb) * L, y=P[:, 1] * L, mode="lines",
                                 name=f"{lp} dep. {int(best['departure_index'])}: {best['dv_ms']:.1f} m/s"))
        if cx.halo is not None:
            h = cx.halo[(cx.halo["lpoint"] == lp)]
            h = h[h["family"] == h["family"].iloc[0]] if len(h) else h
            fig.add_trace(go.Scatter(x=(h["x"] - x_emb) * L, y=h["y"] * L, mode="lines", line=dict(width=1, dash="dot"),
                                     name=f"{lp} halo"))
        e = _encounter_eph(cx, des, r["ca_tdb_jd"])
        if len(e):
            t, X, _ = synodic_track(e)
            k = (t >= r["departure_tdb_jd"] - 5) & (t <= r["encounter_tdb_jd"] + 5)
            fig.add_trace(go.Scatter(x=(X[k, 0] - x_emb) * L, y=X[k, 1] * L, mode="lines",
                                     line=dict(width=1, color="#999"), name=f"{des} ({lp} window)"))
    if not ext:
        return None
    fig.add_trace(go.Scatter(x=[0], y=[0], mode="markers", marker=dict(size=8, color="#2a6fdb"), name="Earth-Moon barycentre"))
    E = np.vstack(ext + [np.zeros((1, 2))])
    lo, hi = E.min(axis=0), E.max(axis=0)
    pad = 0.15 * max(hi - lo) + 1e5
    fig.update_layout(xaxis_title="x from the EMB (km, anti-Sun)", yaxis_title="y (km)", margin=dict(l=60, r=10, t=30, b=40),
                      xaxis=dict(range=[lo[0] - pad, hi[0] + pad]),
                      yaxis=dict(range=[lo[1] - pad, hi[1] + pad], scaleanchor="x", scaleratio=1),
                      legend=dict(font=dict(size=10)))
    return fig


def _inertial_figure(des: str, rows: pd.DataFrame, cx: Context):
    import plotly.graph_objects as go

    if cx.ep is None or cx.bodies is None:
        return None
    fig = go.Figure()
    tmin, tmax = np.inf, -np.inf
    for lp in sorted(rows["lpoint"].unique()):
        hit = _cheapest(rows, cx.ep, lp, "ephemeris")
        if hit is None:
            continue
        best, r = hit
        P = ephemeris_path(r, cx.bodies, cx.gr) / AU_KM
        tmin, tmax = min(tmin, r["departure_tdb_jd"]), max(tmax, r["encounter_tdb_jd"])
        fig.add_trace(go.Scatter(x=P[:, 0], y=P[:, 1], mode="lines",
                                 name=f"{lp} dep. {int(best['departure_index'])}: {best['dv_ms']:.1f} m/s (ephemeris)"))
        e = _encounter_eph(cx, des, r["ca_tdb_jd"])
        if len(e):
            e = e[(e["tdb_jd"] >= r["departure_tdb_jd"]) & (e["tdb_jd"] <= r["encounter_tdb_jd"] + 2)]
            if len(e):
                fig.add_trace(go.Scatter(x=e["x_km"] / AU_KM, y=e["y_km"] / AU_KM, mode="lines",
                                         line=dict(width=1, color="#999"), name=f"{des}"))
    if not np.isfinite(tmin):
        return None
    tt = np.linspace(tmin, tmax, 100)
    earth = helio_ecl_state(399, ts.jd_to_et(tt))
    fig.add_trace(go.Scatter(x=earth[:, 0] / AU_KM, y=earth[:, 1] / AU_KM, mode="lines", line=dict(color="#2a6fdb", width=1),
                             name="Earth"))
    fig.update_layout(xaxis_title="x (au, heliocentric ECLIPJ2000)", yaxis_title="y (au)",
                      margin=dict(l=60, r=10, t=30, b=40), yaxis=dict(scaleanchor="x", scaleratio=1),
                      legend=dict(font=dict(size=10)))
    return fig


def _bplane_figure(mc: pd.DataFrame):
    import plotly.graph_objects as go

    fig = go.Figure()
    for r in mc.itertuples(index=False):
        if not np.isfinite(r.bplane_sma_3sigma_km):
            continue
        x, y = _ellipse(r.bplane_sma_3sigma_km, r.bplane_smi_3sigma_km, r.bplane_angle_deg)
        fig.add_trace(go.Scatter(x=x, y=y, mode="lines", name=f"{r.lpoint} {r.case} {r.strategy}",
                                 hovertemplate=f"3-sigma {r.bplane_sma_3sigma_km:.1f} x {r.bplane_smi_3sigma_km:.1f} km"
                                               f"<extra>{r.strategy}</extra>"))
    fig.update_layout(xaxis_title="B-plane xi (km)", yaxis_title="B-plane eta (km)", margin=dict(l=60, r=10, t=30, b=40),
                      yaxis=dict(scaleanchor="x", scaleratio=1), legend=dict(font=dict(size=10)))
    return fig


def _small_table(df: pd.DataFrame, cols: list[tuple[str, str, str]]) -> str:
    heads = "".join(f"<th>{html.escape(h)}</th>" for _, h, _ in cols)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(getattr(r, c), k)[0]}</td>" for c, _, k in cols) + "</tr>"
                   for r in df.itertuples(index=False))
    return f"<table><thead><tr>{heads}</tr></thead><tbody>{body}</tbody></table>"


def asteroid_html(des: str, rows: pd.DataFrame, cx: Context) -> str:
    parts = []
    tg = cx.targets[cx.targets["designation"] == des] if cx.targets is not None else None
    if tg is not None and len(tg):
        parts.append("<h2>Earth encounters</h2>" + _small_table(tg, [
            ("ca_utc", "closest approach (UTC)", "text"), ("ca_dist_au", "distance (au)", "num4"),
            ("v_rel_kms", "speed (km/s)", "num"), ("H", "H", "num"), ("diameter_m", "diameter (m)", "num")]))
    parts.append("<h2>Flyby options</h2><p class='cap'>Every feasible design, per L-point, departure point and "
                 "model; quasi-impulsive and low thrust are the refinements of the same design.</p>" +
                 _small_table(rows, [c for c in CAT_COLS if c[0] != "designation"]))
    parts.append("<h2>dV per departure point</h2>" + _plot("fig-dv", _dv_figure(rows)))
    syn = _synodic_figure(des, rows, cx)
    if syn is not None:
        parts.append("<h2>Trajectory, synodic Sun-EMB frame (CR3BP design)</h2><p class='cap'>The cheapest CR3BP "
                     "design of each L-point from its halo departure to the flyby, with the halo orbit and the "
                     "asteroid's track over the transfer (DE421 pulsating synodic frame); km from the Earth-Moon "
                     "barycentre.</p>" + _plot("fig-synodic", syn))
    ine = _inertial_figure(des, rows, cx)
    if ine is not None:
        parts.append("<h2>Trajectory, heliocentric ECLIPJ2000 (ephemeris-model design)</h2><p class='cap'>The "
                     "cheapest ephemeris-model design of each L-point re-propagated in the n-body model from its "
                     "stored departure state and impulses, with the asteroid and the Earth over the transfer.</p>"
                     + _plot("fig-inertial", ine))
    if cx.mc is not None:
        mc = cx.mc[cx.mc["designation"] == des]
        if len(mc):
            vis = mc[mc["visible"].astype(bool)]
            parts.append("<h2>Navigation (study 02)</h2>")
            if len(vis):
                parts.append("<p class='cap'>B-plane 3-sigma ellipses of the Monte Carlo per strategy, the cheapest "
                             "(min_dv) and the dearest (max_dv) departure; TCM timing and cost below.</p>"
                             + _plot("fig-bplane", _bplane_figure(vis)))
                parts.append(_small_table(vis, [
                    ("lpoint", "L", "text"), ("case", "case", "text"), ("departure_index", "departure", "num"),
                    ("strategy", "strategy", "text"), ("bplane_sma_3sigma_km", "B-plane 3s a (km)", "num"),
                    ("bplane_smi_3sigma_km", "3s b (km)", "num"), ("miss_p997_km", "miss p99.7 (km)", "num"),
                    ("tcm1_days_before_median", "TCM1 (d before)", "num"),
                    ("tcm2_hours_before_median", "TCM2 (h before)", "num"),
                    ("tcm_total_dv_p997_ms", "TCM dV p99.7 (m/s)", "num"),
                    ("over_budget_share", "over budget", "num3")]))
            else:
                parts.append("<p>Not visible to the camera for six hours before the flyby in any simulated case.</p>")
    if cx.ground is not None:
        gc = cx.ground[cx.ground["designation"] == des]
        if len(gc):
            parts.append("<h2>Ground campaign before departure</h2>" + _small_table(gc, [
                ("lpoint", "L", "text"), ("observable", "observable", "text"),
                ("sigma3_before_km", "a priori 3s before (km)", "num"), ("sigma3_after_km", "after (km)", "num"),
                ("n_campaign_obs", "observations", "num")]))
    return _page(des, "".join(parts), depth=1, plotly=True)


def write(out: Path, results: Path, inp: dict, cfg: dict, src: str, log=None) -> dict:
    """Write the catalogue, the asteroid pages and the assets into the report folder ``out``. Returns counts."""
    try:
        df = view.flyby_rows(results)
    except view.RunIncomplete as exc:
        (out / "catalogue.html").write_text(_page("Flyby catalogue", f"<p class='missing'>{html.escape(str(exc))}</p>"))
        return {"catalogue_rows": 0, "asteroid_pages": 0}
    write_assets(out)
    (out / "catalogue.html").write_text(catalogue_html(df, src))
    cx = Context(results, inp, cfg)
    (out / "asteroids").mkdir(exist_ok=True)
    n = 0
    for des, rows in df.groupby("designation", sort=True):
        (out / "asteroids" / f"{slug(des)}.html").write_text(asteroid_html(des, rows.reset_index(drop=True), cx))
        n += 1
        if log is not None and n % 10 == 0:
            log.info("asteroid pages: %d of %d", n, df["designation"].nunique())
    return {"catalogue_rows": int(len(df)), "asteroid_pages": n}
