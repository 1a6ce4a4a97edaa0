"""The quick-start run's report in a real browser (headless Chromium driven by Selenium): the flyby catalogue
sorts and filters, an asteroid page opens from the table and its interactive figures render, the "what
changed" page lists the artifacts a changed dV budget moved, and no page logs a console error.

Marker ``browser`` (not in the default suite): ``.ci/run`` installs ``chromium`` and ``chromium-driver``
(``scripts/ci/browser_deps.sh``) and runs ``pytest -m browser``. The test runs the quick start
(``config/quick.yaml``) in a scratch directory, then the same with ``impulsive.dv_max_ms`` 40 and
``report.compare_with`` the first run. Screenshots and the run's wall time go to ``$NEOFLYBY_ARTIFACTS``
(default ``test-artifacts/browser``).
"""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import ROOT, catalog_path

pytestmark = pytest.mark.browser

ART = Path(os.environ.get("NEOFLYBY_ARTIFACTS", ROOT / "test-artifacts" / "browser"))


def _smk(wd: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(wd),
           "--configfile", str(ROOT / "config" / "config.yaml"), str(ROOT / "config" / "quick.yaml"), "--cores", "2",
           "--config", f"data={{catalog_path: {catalog_path()}}}", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1800)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    ART.mkdir(parents=True, exist_ok=True)
    wd = tmp_path_factory.mktemp("quick")
    t0 = time.perf_counter()
    r = _smk(wd)
    wall = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr[-3000:]
    prev = wd / "previous_results"
    shutil.copytree(wd / "results", prev, ignore=shutil.ignore_patterns("report"))
    t1 = time.perf_counter()
    r2 = _smk(wd, "impulsive={dv_max_ms: 40}", f"report={{compare_with: {prev}}}")
    wall2 = time.perf_counter() - t1
    assert r2.returncode == 0, r2.stderr[-3000:]
    rep = wd / "results" / "report"
    size = sum(p.stat().st_size for p in rep.rglob("*") if p.is_file())
    (ART / "quick_start.json").write_text(json.dumps({"wall_s": round(wall, 1), "rerun_dv40_wall_s": round(wall2, 1),
                                                      "report_bytes": size}, indent=1))
    return rep


@pytest.fixture(scope="module")
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_path = shutil.which("chromedriver")
    assert binary and driver_path, "chromium and chromedriver are needed: scripts/ci/browser_deps.sh installs them"
    opts = webdriver.ChromeOptions()
    opts.binary_location = binary
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1300,1100",
              "--allow-file-access-from-files"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service(driver_path), options=opts)
    yield d
    d.quit()


def _errors(d) -> list:
    return [e for e in d.get_log("browser") if e.get("level") == "SEVERE"]


def _visible_rows(d):
    from selenium.webdriver.common.by import By

    return [r for r in d.find_elements(By.CSS_SELECTOR, "#catalogue tbody tr") if r.is_displayed()]


def _col(rows, k):
    return [r.find_elements("css selector", "td")[k].get_attribute("data-v") for r in rows]


def test_catalogue_sorts_filters_and_opens_an_asteroid_page(quick, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    d = browser
    d.get((quick / "catalogue.html").as_uri())
    rows = _visible_rows(d)
    assert len(rows) > 3
    heads = d.find_elements(By.CSS_SELECTOR, "#catalogue thead th")
    names = [h.text for h in heads]
    k_dv, k_lp = names.index("dV (m/s)"), names.index("L-point")
    heads[k_dv].click()                                     # ascending
    dv = [float(v) for v in _col(_visible_rows(d), k_dv)]
    assert dv == sorted(dv) and len(set(dv)) > 1
    d.save_screenshot(str(ART / "catalogue_sorted_by_dv.png"))
    heads[k_dv].click()                                     # descending
    dv2 = [float(v) for v in _col(_visible_rows(d), k_dv)]
    assert dv2 == sorted(dv, reverse=True)
    Select(d.find_element(By.ID, "f-lpoint")).select_by_visible_text("L1")
    l1 = _visible_rows(d)
    assert 0 < len(l1) < len(rows) and set(_col(l1, k_lp)) == {"L1"}
    limit = sorted(dv)[len(dv) // 2]
    box = d.find_element(By.ID, "f-dv")
    box.send_keys(f"{limit:.1f}")
    both = _visible_rows(d)
    assert all(float(v) <= round(limit, 1) + 1e-9 for v in _col(both, k_dv)) and set(_col(both, k_lp)) <= {"L1"}
    assert d.find_element(By.ID, "f-count").text.startswith(f"{len(both)} of {len(rows)}")
    d.save_screenshot(str(ART / "catalogue_filtered_L1.png"))
    box.clear()
    Select(d.find_element(By.ID, "f-lpoint")).select_by_visible_text("all")
    link = _visible_rows(d)[0].find_element(By.CSS_SELECTOR, "td a")
    name = link.text
    link.click()
    assert d.find_element(By.TAG_NAME, "h1").text == name
    time.sleep(1.0)
    plots = d.find_elements(By.CSS_SELECTOR, ".js-plotly-plot")
    assert len(plots) >= 2
    for p in plots:                                         # every interactive figure drew its SVG and traces
        assert p.find_elements(By.CSS_SELECTOR, "svg.main-svg") and p.find_elements(By.CSS_SELECTOR, ".scatterlayer .trace")
    n_js = d.execute_script("return typeof Plotly === 'object' && document.querySelectorAll('.js-plotly-plot').length")
    assert n_js == len(plots)
    d.set_window_size(1300, 3000)
    d.save_screenshot(str(ART / "asteroid_page.png"))
    d.set_window_size(1300, 1100)
    assert not _errors(d), _errors(d)


def test_what_changed_page_lists_the_moved_artifacts(quick, browser):
    from selenium.webdriver.common.by import By

    d = browser
    d.get((quick / "index.html").as_uri())
    assert d.find_element(By.LINK_TEXT, "What changed").is_displayed()
    d.find_element(By.LINK_TEXT, "What changed").click()
    rows = d.find_elements(By.CSS_SELECTOR, "#changes tbody tr")
    status = {r.find_elements(By.TAG_NAME, "td")[0].text: r.find_elements(By.TAG_NAME, "td")[1].text for r in rows}
    assert status.get("impulsive/cr3bp.parquet") == "changed"      # the tighter budget drops designs
    assert status.get("ingest/catalog.parquet") == "same"          # upstream of the change: untouched
    d.save_screenshot(str(ART / "what_changed.png"))
    assert not _errors(d), _errors(d)
