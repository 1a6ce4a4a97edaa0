"""The report's page model: one HTML page with sections, numbered figures and tables, and caption templates.

:class:`Page` collects sections in pipeline order and renders a self-contained
``index.html`` (figures are PNG files under ``figures/`` linked relatively,
every table is inline HTML plus a CSV under ``tables/``). Captions come from
the templates of ``workflow/neoflyby/data/captions.yaml`` (:meth:`Page.cap`): a
template names configuration values by section (``{manifolds[dv_ms]}``) and
the values the section builder measured; a caption the builder asks for that
the file lacks, or a field it does not supply, is an error naming both.
"""

from __future__ import annotations

import html
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

from .. import data

CAPTIONS = data.path("captions.yaml")


class CaptionError(KeyError):
    pass


def load_captions(path: Path = CAPTIONS) -> dict[str, str]:
    d = yaml.safe_load(Path(path).read_text())
    if not isinstance(d, dict) or not all(isinstance(v, str) for v in d.values()):
        raise CaptionError(f"{path}: expected a mapping of caption name to template text")
    return d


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
    cfg: dict = field(default_factory=dict)     # the run's configuration (caption fields by section)
    src: str = ""                               # data source line ({src} of the captions)
    captions: dict = field(default_factory=load_captions)
    sections: list = field(default_factory=list)
    n_fig: int = 0
    n_tab: int = 0
    used: set = field(default_factory=set)      # caption names used so far
    empty: str | None = None                    # why the run has no flyby (report.stage.empty_run_reason)

    def cap(self, name: str, **fields) -> str:
        """The caption ``name`` filled from the configuration, ``src`` and ``fields``."""
        if name not in self.captions:
            raise CaptionError(f"{CAPTIONS}: no caption named {name!r}")
        self.used.add(name)
        values = {**self.cfg, "src": self.src, **fields}
        try:
            return self.captions[name].format_map(values)
        except (KeyError, IndexError) as exc:
            raise CaptionError(f"{CAPTIONS}: caption {name!r} needs {exc} (configuration section or a value its "
                               f"builder passes: {sorted(fields)})") from exc

    @property
    def work(self) -> Path:
        """Scratch folder for figures made by the report itself (removed after the build)."""
        return self.out / "_work"

    def new_figure(self, name: str) -> Path:
        """Path under figures/ for a figure the report draws itself."""
        p = self.out / "figures" / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def drawn(self, path: Path, alt: str, caption: str):
        """Add a figure already drawn under figures/ (see :meth:`new_figure`)."""
        self.n_fig += 1
        self.add(f'<figure><img src="figures/{path.name}" alt="{html.escape(alt)}"><figcaption>Figure {self.n_fig}. '
                 f"{caption}</figcaption></figure>")

    def section(self, anchor: str, title: str):
        self.sections.append([anchor, title, []])

    def begin(self, anchor: str, title: str, inp: dict, *needed: str, missing: str) -> bool:
        """Open a section; False (and the ``missing`` text on the page) unless every ``needed`` artifact is
        in ``inp``."""
        self.section(anchor, title)
        if all(n in inp for n in needed):
            return True
        self.missing(missing)
        return False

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

    def json_block(self, caption: str, path) -> None:
        """A captioned JSON document (a stage's facts file) as preformatted text."""
        self.add(f"<p class='cap'>{caption}</p>" + fmt_json(json.loads(Path(path).read_text())))

    def gallery(self, heading: str, folder, prefix: str, text: str | None = None) -> None:
        """Every PNG of ``folder`` as a gallery under figures/<prefix>/, headed by ``heading`` (and ``text``)."""
        pngs = sorted(Path(folder).glob("*.png"))
        self.add(f"<h3>{heading} ({len(pngs)})</h3>")
        if text:
            self.text(text)
        self.add('<div class="gallery">' + "".join(
            self.figure(p, html.escape(p.stem.replace("_", " ")), name=f"{prefix}/{p.name}", gallery=True)
            for p in pngs) + "</div>")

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


def fmt_json(d) -> str:
    return "<pre>" + html.escape(json.dumps(d, indent=1, default=str)) + "</pre>"
