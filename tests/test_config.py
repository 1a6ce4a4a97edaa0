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


def _numeric_keys(node, path=()):
    """(key path, schema node, is an array of numbers) of every numeric key of the schema."""
    t = node.get("type")
    if t == "object":
        for k, v in node.get("properties", {}).items():
            yield from _numeric_keys(v, path + (k,))
    elif t in ("number", "integer"):
        yield path, node, False
    elif t == "array" and node.get("items", {}).get("type") in ("number", "integer"):
        yield path, node["items"], True


def _out_of_range(n):
    if "exclusiveMinimum" in n:
        return n["exclusiveMinimum"]
    if "minimum" in n:
        return n["minimum"] - 1
    if "exclusiveMaximum" in n:
        return n["exclusiveMaximum"]
    if "maximum" in n:
        return n["maximum"] + 1
    return None


def test_every_numeric_key_rejects_nan_inf_and_out_of_range_values_naming_the_key():
    """Walks every numeric key of the schema (scalars and the items of numeric lists) with NaN, +inf and a value
    just past its bound; each must stop validation with a message naming that key."""
    from neoflyby.config import schema

    base = load_config()
    tried, unbounded = 0, []
    for path, node, is_array in _numeric_keys(schema()):
        oor = _out_of_range(node)
        if oor is None:
            unbounded.append(".".join(path))
        for bad in (float("nan"), float("inf"), oor):
            if bad is None:
                continue
            cfg = copy.deepcopy(base)
            parent = cfg
            for k in path[:-1]:
                parent = parent.setdefault(k, {})
            if is_array:
                cur = list(parent.get(path[-1]) or [1.0])
                cur[0] = bad
                parent[path[-1]] = cur
            else:
                parent[path[-1]] = bad
            with pytest.raises(ConfigError) as e:
                validate_config(cfg)
            key = ".".join(path) + (".0" if is_array else "")
            assert f"'{key}'" in str(e.value), (key, bad, str(e.value))
            tried += 1
    assert not unbounded, f"numeric keys without a bound: {unbounded}"
    assert tried > 600


@pytest.mark.parametrize("overlay, keys", [
    ({"window": {"start_utc": "2031-01-01"}}, ["window.start_utc", "window.end_utc"]),
    ({"window": {"start_utc": "2019-13-45"}}, ["window.start_utc"]),
    ({"tours": {"sequences": {"start_utc": "1700-01-01"}}}, ["tours.sequences.start_utc"]),
    ({"mass": {"flyby": {"fit": {"log10_min": 17}}}}, ["mass.flyby.fit.log10_min", "mass.flyby.fit.log10_max"]),
    ({"navigation": {"dv_max_analysed_ms": 85}}, ["navigation.dv_max_analysed_ms", "navigation.dv_budget_ms"]),
    ({"mass": {"flyby": {"masses_kg": [1e20]}}}, ["mass.flyby.masses_kg", "mass.flyby.fit.log10_max"]),
    ({"tours": {"sequences": {"leg_min_days": 500}}}, ["tours.sequences.leg_min_days", "tours.sequences.leg_max_days"]),
    ({"impulsive": {"dv_max_ms": 120}}, ["impulsive.dv_max_ms", "impulsive.search_dv_ceiling_ms"]),
    ({"low_thrust": {"dv_budget_ms": 90}}, ["low_thrust.dv_budget_ms", "low_thrust.search_dv_ceiling_ms"]),
    ({"impulsive": {"tof_max_days": 160}}, ["impulsive.tof_max_days", "impulsive.search_tof_ceiling_days"]),
    ({"impulsive": {"tof_max_days": 90}}, ["impulsive.tof_max_days", "impulsive.tof_levels_days",
                                            "impulsive.search_tof_ceiling_days"]),
    ({"navigation": {"scenarios": {"thruster_dv_budget_ms": [70, 100]}}},
     ["navigation.dv_max_analysed_ms", "navigation.scenarios.thruster_dv_budget_ms"]),
    ({"navigation": {"scenarios": {"thruster_dv_budget_ms": []}}},
     ["navigation.scenarios.thruster_pct", "navigation.scenarios.thruster_dv_budget_ms"]),
])
def test_cross_field_rules_and_dates_name_every_key(overlay, keys):
    cfg = copy.deepcopy(load_config())

    def merge(a, b):
        for k, v in b.items():
            if isinstance(v, dict):
                merge(a[k], v)
            else:
                a[k] = v

    merge(cfg, overlay)
    with pytest.raises(ConfigError) as e:
        validate_config(cfg)
    for k in keys:
        assert f"'{k}'" in str(e.value), (k, str(e.value))


def test_command_line_lists_are_coerced_item_by_item():
    cfg = copy.deepcopy(load_config())
    cfg["halo"]["extents_km"] = ["500000", "1500000", "800000"]
    cfg["navigation"]["scenarios"]["vlim"] = "[7, 9]"
    validate_config(cfg)
    assert cfg["halo"]["extents_km"] == [500000.0, 1500000.0, 800000.0]
    assert cfg["navigation"]["scenarios"]["vlim"] == [7, 9]
    cfg["halo"]["extents_km"] = ["nan", "1500000", "800000"]
    with pytest.raises(ConfigError, match="'halo.extents_km.0': nan is not a finite number"):
        validate_config(cfg)


def test_test_configuration_is_a_small_overlay_of_the_main_one():
    """The overlay merges key by key (lists replaced), validates, and changes only the keys it names."""
    from neoflyby.config import load_overlay, merge

    assert merge({"a": {"b": 1, "c": [1, 2]}, "d": 0}, {"a": {"c": [3]}}) == {"a": {"b": 1, "c": [3]}, "d": 0}
    over = yaml.safe_load((ROOT / "tests" / "config" / "config.yaml").read_text())
    main, merged = load_config(), load_overlay(ROOT / "tests" / "config" / "config.yaml")

    def leaves(d, path=()):
        for k, v in d.items():
            if isinstance(v, dict):
                yield from leaves(v, path + (k,))
            else:
                yield path + (k,), v

    def get(d, path):
        for k in path:
            d = d[k]
        return d

    changed = {p for p, v in leaves(merged) if get(main, p) != v}
    assert changed == {p for p, _ in leaves(over)} - {p for p, v in leaves(over) if get(main, p) == v}
    assert len(list(leaves(over))) < 60 and len((ROOT / "tests" / "config" / "config.yaml").read_text().splitlines()) < 90


def test_every_schema_key_is_described_and_the_reference_is_current():
    from neoflyby.config import reference_markdown, schema

    undescribed = []

    def walk(node, path):
        for k, v in node.get("properties", {}).items():
            if len(v.get("description", "")) < 10:
                undescribed.append(".".join(path + [k]))
            walk(v, path + [k])

    walk(schema(), [])
    assert not undescribed, undescribed
    assert (ROOT / "config" / "README.md").read_text() == reference_markdown(), \
        "config/README.md is stale: run neoflyby config-doc --write config/README.md"


def test_derived_values_follow_the_spacecraft_and_cannot_be_set_apart():
    """Each spacecraft is described once; its stages' keys and the 1.5 m/s impulse cap are computed."""
    import copy

    import yaml

    from neoflyby.config import DEFAULT_CONFIG, DERIVED, ConfigError, _get, validate_config

    raw = yaml.safe_load(DEFAULT_CONFIG.read_text())
    assert not any(_get(raw, k) is not None for k in DERIVED), "config/config.yaml writes a derived key"
    cfg = validate_config(copy.deepcopy(raw))
    assert cfg["refine"]["impulse_cap_ms"] == pytest.approx(5e-3 * 20 * 60 / 4.0)     # 5 mN x 20 min / 4 kg
    assert cfg["low_thrust"]["mass_kg"] == cfg["refine"]["mass_kg"] == 4.0
    assert cfg["tours"]["approach"]["reach"]["mass_kg"] == cfg["tours"]["reference_tour"]["mass_kg"] == 24
    heavier = copy.deepcopy(raw)
    heavier["spacecraft"]["cubesat"]["mass_kg"] = 6.0
    h = validate_config(heavier)
    assert h["refine"]["mass_kg"] == h["low_thrust"]["mass_kg"] == 6.0
    assert h["refine"]["impulse_cap_ms"] == pytest.approx(1.0)
    assert validate_config(copy.deepcopy(cfg)) == cfg          # a validated configuration validates again
    bad = copy.deepcopy(cfg)
    bad["low_thrust"]["isp_s"] = 3000
    with pytest.raises(ConfigError, match=r"'low_thrust.isp_s': derived from spacecraft.cubesat.low_thrust.isp_s"):
        validate_config(bad)



def test_live_overlay_validates_alone_and_over_the_test_configuration():
    """config/live.yaml (the README's "today's sky") merges and validates over the main configuration and
    over the small test overlay; it switches the sources and the window only."""
    import yaml

    from neoflyby.config import load_overlay, merge, validate_config

    live = load_overlay(ROOT / "config" / "live.yaml")
    assert live["ingest"]["source"] == "live" and live["covariances"]["source"] == "sbdb"
    assert live["window"] == {"start_utc": "2027-01-01", "end_utc": "2035-12-31"}
    small = load_overlay(ROOT / "tests" / "config" / "config.yaml")
    both = merge(small, yaml.safe_load((ROOT / "config" / "live.yaml").read_text()))
    validate_config(both)
    assert both["catalog"]["select"] == small["catalog"]["select"] and both["ingest"]["source"] == "live"


def test_the_tof_ceiling_counts_as_a_searched_level():
    """A TOF limit equal to the ceiling needs no level below it; one between two levels is accepted (it is
    answered at the shorter level)."""
    cfg = copy.deepcopy(load_config())
    cfg["impulsive"]["tof_levels_days"] = []
    validate_config(cfg)
    cfg = copy.deepcopy(load_config())
    cfg["impulsive"]["tof_max_days"] = 125
    validate_config(cfg)
