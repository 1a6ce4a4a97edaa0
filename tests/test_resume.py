"""Crash recovery: SIGKILL in the middle of a sharded rule, then ``neoflyby resume``, equals an uninterrupted run.

Slow (two runs of the test configuration's whole DAG, ~15 min on 2 cores): ``pytest -m slow tests/test_resume.py``.
``NEOFLYBY_RESUME_REFERENCE=<dir>`` reuses a finished uninterrupted run of the test configuration as the
reference instead of making one.
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, catalog_path

from neoflyby.config import load_overlay


def _config(wd: Path) -> Path:
    cfg = load_overlay(ROOT / "tests" / "config" / "config.yaml")   # the test overlay merged into the main config
    cfg["data"]["catalog_path"] = str(catalog_path())
    p = wd / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def _smk(wd: Path, cfg: Path, *extra) -> list[str]:
    return [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(wd),
            "--configfile", str(cfg), "--cores", "2", *extra]


def kill_in_rule(wd: Path, cfg: Path, rule: str, after_s: float = 3.0, timeout_s: float = 1800) -> str:
    """Start the DAG, SIGKILL Snakemake and all its jobs ``after_s`` after a job of ``rule`` has started."""
    log = wd / "killed_run.log"
    with open(log, "w") as out:
        proc = subprocess.Popen(_smk(wd, cfg), stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    t0 = time.time()
    try:
        while time.time() - t0 < timeout_s:
            if f"[{rule} " in log.read_text() and "started" in log.read_text().split(f"[{rule} ", 1)[1][:80]:
                time.sleep(after_s)
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                return log.read_text()
            if proc.poll() is not None:
                raise AssertionError(f"the run ended before {rule} started:\n{log.read_text()[-2000:]}")
            time.sleep(0.5)
        raise AssertionError(f"{rule} did not start within {timeout_s} s")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


@pytest.mark.slow
def test_sigkill_in_a_sharded_rule_then_resume_equals_an_uninterrupted_run(tmp_path):
    ref_env = os.environ.get("NEOFLYBY_RESUME_REFERENCE")
    if ref_env:
        ref = Path(ref_env)
    else:
        ref = tmp_path / "ref"
        ref.mkdir()
        r = subprocess.run(_smk(ref, _config(ref)), capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-3000:]
    wd = tmp_path / "killed"
    wd.mkdir()
    cfg = _config(wd)
    kill_in_rule(wd, cfg, "impulsive_cr3bp_batch")
    # the killed run left its lock: a plain rerun refuses (this is what resume is for)
    r = subprocess.run(_smk(wd, cfg), capture_output=True, text=True)
    assert r.returncode != 0 and "cannot be locked" in (r.stdout + r.stderr)
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "resume", "--directory", str(wd), "--snakefile",
                        str(ROOT / "Snakefile"), "--configfile", str(cfg)], capture_output=True, text=True)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    assert not list((wd / "results").rglob(".*.tmp"))
    d = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(wd / "results"), str(ref / "results")],
                       capture_output=True, text=True)
    assert d.returncode == 0, d.stdout[-3000:] + d.stderr
