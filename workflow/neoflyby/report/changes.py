"""The report's "what changed" page: this run against a previous one, from :mod:`neoflyby.diff`.

Built when ``report.compare_with`` names a previous run (its results directory, or a summary JSON written by
``neoflyby diff --write-summary``); tolerances from ``report.compare_tolerances`` (the diff's YAML), else the
diff's defaults (relative 1e-9, wall-clock columns ignored). The page lists every artifact with its status,
row counts and keys only on one side, and per differing column the count of rows beyond tolerance and the
largest difference with an example; the diff's own text report closes the page.
"""

from __future__ import annotations

import html
from pathlib import Path

from .. import diff


def build(results: Path, previous: str, tolerances: str | None = None) -> tuple[str, dict]:
    """(HTML body, counts) of the comparison previous -> this run. A side that cannot be read gives a page
    naming it instead (the report is still written)."""
    try:
        a = diff.load_side(previous)
        b = diff.load_side(results)
        rep = diff.compare(a, b, diff.Tolerances.load(tolerances))
    except diff.DiffError as exc:
        return (f"<p class='missing'>The comparison with <code>{html.escape(str(previous))}</code> could not be "
                f"made: {html.escape(str(exc))}</p>"), {"compared": 0, "differ": 0}
    n_bad = sum(not r["ok"] for r in rep["artifacts"]) + len(rep["only_in_a"]) + len(rep["only_in_b"])
    head = (f"<p class='cap'>This run (B, <code>{html.escape(str(results))}</code>) against "
            f"<code>{html.escape(str(previous))}</code> (A): {len(rep['artifacts'])} artifacts compared, "
            f"<b>{n_bad} differ</b>. Tolerances: "
            f"{html.escape(str(tolerances)) if tolerances else 'the diff defaults (relative 1e-9)'}; wall-clock "
            f"columns never count.</p>")
    rows = []
    for n in rep["only_in_a"]:
        rows.append((n, "removed", "", "only in the previous run"))
    for n in rep["only_in_b"]:
        rows.append((n, "new", "", "only in this run"))
    for r in rep["artifacts"]:
        ro = r.get("rows") or {}
        counts = f"{ro.get('n_a', '')} → {ro.get('n_b', '')}" if "n_a" in ro else ""
        what = []
        sc = r.get("schema") or {}
        if sc.get("added"):
            what.append("columns added: " + ", ".join(sc["added"]))
        if sc.get("removed"):
            what.append("columns removed: " + ", ".join(sc["removed"]))
        if ro.get("n_only_in_a"):
            what.append(f"{ro['n_only_in_a']} rows only before, e.g. {', '.join(map(str, ro['only_in_a'][:3]))}")
        if ro.get("n_only_in_b"):
            what.append(f"{ro['n_only_in_b']} rows only now, e.g. {', '.join(map(str, ro['only_in_b'][:3]))}")
        for v in r.get("values", []):
            if "stat" in v:
                what.append(f"{v['column']}.{v['stat']}: {v['a']} → {v['b']}")
            else:
                ex = v["examples"][0] if v["examples"] else {}
                mx = f", largest {v['max_abs_diff']:.3g} {v['unit']}" if v.get("max_abs_diff") is not None else ""
                what.append(f"{v['column']}: {v['n_differ']} rows{mx} (e.g. {ex.get('key')}: {ex.get('a')} → "
                            f"{ex.get('b')})")
        rows.append((r["artifact"], "same" if r["ok"] else "changed", counts,
                     "<br>".join(html.escape(w, quote=False) for w in what)))
    order = {"changed": 0, "new": 1, "removed": 2, "same": 3}
    rows.sort(key=lambda t: (order[t[1]], t[0]))
    trs = "".join(f"<tr class='{st}'><td>{html.escape(n)}</td><td>{st}</td><td>{c}</td><td>{w}</td></tr>"
                  for n, st, c, w in rows)
    table = (f"<table id='changes' class='text'><thead><tr><th>artifact</th><th>status</th><th>rows</th>"
             f"<th>what changed</th></tr></thead><tbody>{trs}</tbody></table>")
    text = f"<h2>The diff's report</h2><pre>{html.escape(diff.render(rep))}</pre>"
    return head + table + text, {"compared": len(rep["artifacts"]), "differ": n_bad}
