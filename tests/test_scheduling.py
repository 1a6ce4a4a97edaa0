"""Scheduling: the rule priorities of workflow/rules/common.smk rank every job above the jobs that wait for it
(a bottom level can only fall along the DAG), and the background rules take resources.background_threads."""
import sys

import yaml
from conftest import ROOT, catalog_path

from neoflyby.config import load_overlay

sys.path.insert(0, str(ROOT / "tests" / "benchmarks"))
import schedule_sim  # noqa: E402


def _dry_run_jobs(tmp_path, **resources):
    cfg = load_overlay(ROOT / "config" / "config.yaml")
    cfg["data"]["catalog_path"] = str(catalog_path())
    cfg["resources"].update(resources)
    p = tmp_path / "config.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return schedule_sim.dry_run_jobs(tmp_path, p)


def test_every_job_outranks_the_jobs_that_wait_for_it(tmp_path):
    jobs = _dry_run_jobs(tmp_path)
    assert len(jobs) > 50                                   # the full DAG: every stage and its shards
    producer = {o: j for j in jobs for o in j["outputs"]}
    edges = [(producer[i], j) for j in jobs for i in j["inputs"] if i in producer]
    assert len(edges) > len(jobs)
    bad = sorted({(a["rule"], a["priority"], b["rule"], b["priority"]) for a, b in edges
                  if a["priority"] < b["priority"]})
    assert not bad, f"producers ranked below their consumers: {bad}"
    assert all(j["priority"] > 0 for j in jobs)


def test_no_job_of_the_default_config_waits_for_two_cores(tmp_path):
    """On 2 cores a 2-thread job starts only when both are free, and Snakemake leaves the freed core idle while
    it waits (the reach screen waited 10 min behind the LIDAR job at 75dd40e): the defaults give every job one
    thread."""
    jobs = _dry_run_jobs(tmp_path)
    many = sorted({(j["rule"], j["threads"]) for j in jobs if j["threads"] > 1})
    assert not many, f"jobs with more than one thread by default: {many}"


def test_background_rules_take_their_own_thread_count(tmp_path):
    jobs = _dry_run_jobs(tmp_path, parallel_threads=2, background_threads=1)
    threads = {j["rule"]: j["threads"] for j in jobs}
    assert {threads[r] for r in ("lidar", "mass_sensitivity", "mass_estimates")} == {1}
    assert threads["initial_orbits"] == 2 and threads["impulsive_reach"] == 2
