"""Rule `report`: results/report/index.html with figures/ and tables/, built in a scratch directory first."""
import shutil
import time
from pathlib import Path

from neoflyby.report import stage as report
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
with rule_logging(sm.log[0], "report") as log:
    t0 = time.perf_counter()
    out = Path(sm.output[0])
    tmp = out.with_name(out.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir(parents=True)
    inputs = {k: v for k, v in sm.input.items()}
    log.info("read %d inputs: %s", len(inputs), ", ".join(sorted(inputs)))
    n = report.build(tmp, inputs, dict(sm.params.cfg))
    if out.exists():
        shutil.rmtree(out)
    tmp.rename(out)
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    log.info("wrote %s/index.html: %d figures, %d tables, %d of %d caption templates used, %.1f MB in all, %.1f s",
             out, n["figures"], n["tables"], n["captions"], n["caption_templates"], size / 1e6, time.perf_counter() - t0)
    log.info("unused caption templates: %s", ", ".join(n["unused_captions"]) or "none")
    log.info("flyby catalogue: %d designs, %d asteroid pages%s", n["catalogue_rows"], n["asteroid_pages"],
             f"; what changed: {n['changes_differ']} of {n['changes_compared']} artifacts differ"
             if "changes_compared" in n else "")
