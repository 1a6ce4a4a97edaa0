"""The execution profiles name real rules, and rule resources do not depend on how Snakemake was started."""
import subprocess
import sys

import yaml
from conftest import ROOT


def _rules() -> set[str]:
    r = subprocess.run([sys.executable, "-m", "snakemake", "--list-rules", "--snakefile", str(ROOT / "Snakefile"),
                        "--directory", str(ROOT)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return {ln.strip() for ln in r.stdout.splitlines() if ln.strip()}


def test_slurm_profile_resources_name_real_rules_and_leave_cpus_to_threads():
    prof = yaml.safe_load((ROOT / "config" / "profiles" / "slurm" / "config.yaml").read_text())
    rules = _rules()
    unknown = sorted(set(prof["set-resources"]) - rules)
    assert not unknown, f"set-resources names no rule: {unknown}"
    # CPUs per job come from the rule's threads; a cpus_per_task anywhere would override them
    assert "cpus_per_task" not in prof["default-resources"]
    assert not [r for r, v in prof["set-resources"].items() if "cpus_per_task" in v]
    assert prof["slurm-status-command"] == "squeue"


def test_no_rule_takes_its_threads_from_the_command_line():
    for smk in (ROOT / "workflow" / "rules").glob("*.smk"):
        assert "workflow.cores" not in smk.read_text(), f"{smk.name}: threads must come from the config"
