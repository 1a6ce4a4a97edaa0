"""The test configuration through the SLURM executor on a real cluster (issue 17).

Needs a running cluster: ``scripts/ci/slurm_cluster.sh up`` (``.ci/run`` does it, then runs
``pytest -m slurm``, then ``down``), or a site's cluster with a partition "compute". Selected with ``-m slurm``; not part of
the default run. The profile's own settings (``config/profiles/slurm``) are used as a user would, with
``slurm_partition`` "compute" as the script's cluster names it.

1. The whole DAG of ``tests/config/config.yaml`` through ``snakemake --profile config/profiles/slurm``; one
   job of the impulsive stage is cancelled with ``scancel`` while it runs, so the run stops with an error.
2. The documented resume, ``neoflyby resume ... -- --profile config/profiles/slurm``, finishes the run.
3. Every artifact against ``tests/expected/summary.json`` - the record of the local run of the same
   configuration - with ``neoflyby diff`` and the committed tolerances (exit 0).
"""
import os
import re
import shutil
import subprocess
import sys
import time

import pytest
import yaml
from conftest import ROOT, catalog_path

from neoflyby.config import load_overlay

pytestmark = pytest.mark.slurm

PROFILE = ROOT / "config" / "profiles" / "slurm"
CANCEL_RULE = "impulsive_cr3bp_batch"


def _say(msg: str) -> None:
    print(f"[slurm test] {msg}", file=sys.stderr, flush=True)


def _squeue() -> list[tuple[str, str, str]]:
    """(job id, state, comment) of this user's jobs."""
    r = subprocess.run(["squeue", "-h", "-u", os.environ.get("USER", "root"), "-o", "%i|%T|%k"],
                       capture_output=True, text=True, timeout=30)
    return [tuple(line.split("|", 2)) for line in r.stdout.splitlines() if line.count("|") == 2]


def _accounted(since: str) -> list[tuple[str, str, str]]:
    """(job id, state, comment) of every job accounted since ``since`` (sacct, i.e. through slurmdbd)."""
    r = subprocess.run(["sacct", "-X", "-n", "-P", "-S", since, "-u", os.environ.get("USER", "root"),
                        "-o", "JobID,State,Comment%200"],
                       capture_output=True, text=True, timeout=60)
    return [tuple(line.split("|", 2)) for line in r.stdout.splitlines() if line.count("|") == 2]


@pytest.fixture(scope="module")
def cluster():
    if shutil.which("sbatch") is None:
        pytest.fail("no SLURM client: run `scripts/ci/slurm_cluster.sh up` first")
    r = subprocess.run(["sinfo", "-h", "-p", "compute", "-o", "%t"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and r.stdout.strip() in ("idle", "mix", "alloc"), \
        f"no usable partition compute (run `scripts/ci/slurm_cluster.sh up`): {r.stdout} {r.stderr}"


def test_test_configuration_through_slurm_with_scancel_and_resume(cluster, tmp_path):
    wd = tmp_path / "slurm_run"
    wd.mkdir()
    cfg = load_overlay(ROOT / "tests" / "config" / "config.yaml")
    cfg["data"]["catalog_path"] = str(catalog_path())
    cfgfile = wd / "config.yaml"
    cfgfile.write_text(yaml.safe_dump(cfg))
    since = time.strftime("%Y-%m-%dT%H:%M:%S")
    smk = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "--directory", str(wd),
           "--configfile", str(cfgfile), "--profile", str(PROFILE)]
    t0 = time.perf_counter()
    log1 = open(wd / "snakemake_1.log", "w")
    proc = subprocess.Popen(smk, stdout=log1, stderr=subprocess.STDOUT, text=True)
    cancelled = None
    try:
        deadline = time.time() + 1500
        while proc.poll() is None and time.time() < deadline:
            if cancelled is None:
                for jid, state, comment in _squeue():
                    if state == "RUNNING" and comment.startswith(f"rule_{CANCEL_RULE}"):
                        time.sleep(3)        # let it work a little
                        subprocess.run(["scancel", jid], check=True, timeout=30)
                        cancelled = (jid, comment)
                        _say(f"scancel {jid} ({comment}) after {time.perf_counter() - t0:.0f} s")
                        break
            time.sleep(1)
        if proc.poll() is None:
            proc.kill()
            pytest.fail("the first SLURM run did not end within 25 minutes")
    finally:
        log1.close()
    first = (wd / "snakemake_1.log").read_text()
    t1 = time.perf_counter()
    assert cancelled is not None, f"no running {CANCEL_RULE} job was seen to cancel:\n{first[-3000:]}"
    assert proc.returncode != 0, "the run with a cancelled job must fail"
    _say(f"first run ended with exit {proc.returncode} after {t1 - t0:.0f} s")

    # the documented resume, on the same profile
    r = subprocess.run([sys.executable, "-m", "neoflyby.cli", "resume", "--directory", str(wd),
                        "--snakefile", str(ROOT / "Snakefile"), "--configfile", str(cfgfile), "--",
                        "--profile", str(PROFILE)], capture_output=True, text=True, timeout=1800)
    (wd / "snakemake_resume.log").write_text(r.stdout + r.stderr)
    t2 = time.perf_counter()
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    _say(f"resume finished after {t2 - t1:.0f} s (total {t2 - t0:.0f} s)")

    ours = _accounted(since)       # this user's jobs since the start (the Comment names the rule where the
    states = {}                    # cluster stores comments: AccountingStoreFlags=job_comment)
    for _, state, _ in ours:
        states[state.split()[0]] = states.get(state.split()[0], 0) + 1
    _say(f"SLURM jobs accounted: {len(ours)} ({states})")
    assert any(j[0] == cancelled[0] and j[1].startswith("CANCELLED") for j in ours), ours
    n_submitted = len(re.findall(r"Job \d+ has been submitted with SLURM jobid", first + r.stdout + r.stderr))
    _say(f"jobs submitted (Snakemake log lines): {n_submitted}")
    assert states.get("COMPLETED", 0) >= 30

    exp = ROOT / "tests" / "expected"
    d = subprocess.run([sys.executable, "-m", "neoflyby.cli", "diff", str(wd / "results"), str(exp / "summary.json"),
                        "--tolerances", str(exp / "tolerances.yaml")], capture_output=True, text=True, timeout=600)
    last = [ln for ln in d.stdout.splitlines() if ln.startswith(("WITHIN TOLERANCE", "DIFFERENT"))]
    _say(f"neoflyby diff against the local run's record: exit {d.returncode}; {' '.join(last) or d.stdout[-200:]}")
    assert d.returncode == 0, (d.stdout + d.stderr)[-4000:]
