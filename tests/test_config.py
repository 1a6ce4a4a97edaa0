"""Configuration validation: wrong keys and types stop with the key named."""
import copy
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT

from neoflyby.config import ConfigError, load_config, validate_config


def test_default_config_is_valid():
    cfg = load_config()
    assert cfg["targets"]["h_max"] == 22.5
    assert abs(cfg["cr3bp"]["mu"] - 3.0404e-6) < 1e-9


def test_wrong_key_and_type_are_named():
    cfg = copy.deepcopy(load_config())
    cfg["targets"]["h_mx"] = 22
    cfg["close_approaches"]["dist_max_au"] = "far"
    with pytest.raises(ConfigError) as e:
        validate_config(cfg)
    msg = str(e.value)
    assert "'targets.h_mx': unknown key" in msg
    assert "'close_approaches.dist_max_au'" in msg and "not of type 'number'" in msg


def test_mu_matches_de421_gms():
    from neoflyby.constants import sun_emb_mu

    assert abs(load_config()["cr3bp"]["mu"] - sun_emb_mu()) < 1e-12


def test_snakemake_stops_at_startup_on_bad_config(tmp_path):
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    cfg["ingest"]["sauce"] = "live"
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--configfile", str(bad)],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "'ingest.sauce': unknown key" in (r.stdout + r.stderr)


def test_command_line_strings_are_coerced_to_schema_types():
    """Snakemake's --config 'impulsive={dv_max_ms: 90}' delivers '90'; the validator accepts it as a number, and a
    non-number string is still rejected with the key named."""
    import copy

    import pytest

    from neoflyby.config import ConfigError, load_config, validate_config

    cfg = copy.deepcopy(load_config())
    cfg["impulsive"]["dv_max_ms"] = "90"
    cfg["impulsive"]["polish"] = "false"
    cfg["impulsive"]["n_batches"] = "4"
    validate_config(cfg)
    assert cfg["impulsive"]["dv_max_ms"] == 90.0 and cfg["impulsive"]["polish"] is False
    assert cfg["impulsive"]["n_batches"] == 4
    cfg["impulsive"]["dv_max_ms"] = "ninety"
    with pytest.raises(ConfigError, match="impulsive.dv_max_ms"):
        validate_config(cfg)
