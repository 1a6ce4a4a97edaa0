"""Configuration loading and validation against the JSON schema.

The schema lives at ``workflow/neoflyby/data/config.schema.json`` (the Snakefile
and the CLI both validate with it). Errors name the key path and what was
expected, e.g. ``config key 'targets.h_mx': unknown key``.

Three checks the schema language cannot state run after it, at start-up
(before any rule, so a bad value never costs upstream work):

* every number anywhere in the configuration is finite (JSON Schema's
  ``minimum`` lets NaN through, since every comparison with NaN is false);
* every date key parses as an ISO UTC date inside DE421's coverage
  (:data:`DATE_KEYS`);
* the cross-field rules of :data:`CROSS_RULES`, each failure one message
  naming both keys.

Values that follow from others are computed, not written (:data:`DERIVED`):
``cr3bp.mu`` from the DE421 GMs, and the stages' spacecraft keys (mass,
thrust, Isp, the intermediate impulse cap) from the ``spacecraft`` section,
where each spacecraft is described once. A configuration may carry a derived
key only with its derived value (a validated configuration written back to
YAML validates again); any other value is an error naming the key to set.
"""

from __future__ import annotations

import json
import math
import warnings
from functools import lru_cache
from pathlib import Path

import jsonschema
import yaml

from . import data
from .constants import GM_EMB, GM_SUN

SCHEMA_PATH = data.path("config.schema.json")
# the default configuration: in a checkout data/config.yaml links to config/config.yaml (resolved here, so
# messages name the file users edit); an installed wheel carries its content
DEFAULT_CONFIG = data.path("config.yaml").resolve()


class ConfigError(ValueError):
    pass


@lru_cache(maxsize=1)
def schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text())


def _fill_defaults(node: dict, sch: dict) -> None:
    for key, sub in sch.get("properties", {}).items():
        if "default" in sub and key not in node:
            node[key] = sub["default"]
        if isinstance(node.get(key), dict) and sub.get("type") == "object":
            _fill_defaults(node[key], sub)


def _describe(err: jsonschema.ValidationError) -> str:
    path = ".".join(str(p) for p in err.absolute_path)
    if err.validator == "additionalProperties":
        extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
        where = f"{path}." if path else ""
        allowed = ", ".join(sorted(err.schema.get("properties", {})))
        return "; ".join(f"config key '{where}{k}': unknown key (allowed here: {allowed})" for k in extra)
    if err.validator == "required":
        return f"config key '{path or '<top>'}': {err.message}"
    return f"config key '{path or '<top>'}': {err.message}"


def _coerce_value(v, sub: dict):
    """A string (or a list of strings) from the command line turned into the schema's type when it parses."""
    t = sub.get("type")
    if isinstance(v, list) and t == "array":
        return [_coerce_value(x, sub.get("items", {})) for x in v]
    if not isinstance(v, str):
        return v
    try:
        if t == "number":
            return float(v)
        if t == "integer" and v.strip().lstrip("+-").isdigit():
            return int(v)
        if t == "boolean" and v.strip().lower() in ("true", "false"):
            return v.strip().lower() == "true"
        if t == "array" and v.strip().startswith("["):
            return _coerce_value(yaml.safe_load(v), sub)
    except (ValueError, yaml.YAMLError):
        pass
    return v


def _coerce_strings(node, sch: dict) -> None:
    """Snakemake's ``--config 'stage={key: 90}'`` delivers nested values - list items too - as strings: turn a
    string into the number/integer/boolean/array the schema asks for when it parses as one (anything else is
    left for the validator)."""
    if not isinstance(node, dict):
        return
    for key, sub in sch.get("properties", {}).items():
        if key not in node:
            continue
        v = node[key]
        if isinstance(v, dict) and sub.get("type") == "object":
            _coerce_strings(v, sub)
        else:
            node[key] = _coerce_value(v, sub)


def _non_finite(node, path: str = "") -> list[str]:
    """Messages for every NaN or infinite number in the configuration."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _non_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _non_finite(v, f"{path}.{i}")
    elif isinstance(node, float) and not math.isfinite(node):
        out.append(f"config key '{path}': {node} is not a finite number")
    return out


def _get(cfg: dict, key: str):
    node = cfg
    for k in key.split("."):
        if not isinstance(node, dict) or k not in node:
            return None
        node = node[k]
    return node


# ISO UTC dates of the configuration (checked to parse and to fall inside DE421's coverage)
DATE_KEYS = ("window.start_utc", "window.end_utc", "tours.sequences.start_utc")


def _dates(cfg: dict) -> tuple[dict, list[str]]:
    # local on purpose: DE421 (numba) and the time scales (astropy) cost 0.8 s, and this module is read by
    # the Snakefile and the command line at start-up
    from .ephem.de421 import coverage_tdb_jd
    from .timescales import utc_to_tdb_jd

    lo, hi = coverage_tdb_jd()
    jd, errs = {}, []
    for key in DATE_KEYS:
        v = _get(cfg, key)
        if v is None:
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # ERFA's "dubious year" for dates without leap-second data
                j = float(utc_to_tdb_jd(str(v)))
        except ValueError:
            errs.append(f"config key '{key}': {v!r} is not an ISO UTC date (expected YYYY-MM-DD or "
                        f"YYYY-MM-DDTHH:MM:SS)")
            continue
        if not lo <= j <= hi:
            errs.append(f"config key '{key}': {v} is outside the DE421 ephemeris (TDB JD {lo:.1f}-{hi:.1f})")
            continue
        jd[key] = j
    return jd, errs


# (first key, second key, rule, what is expected) - values of both keys are passed to the rule
CROSS_RULES = [
    ("impulsive.dv_max_ms", "impulsive.search_dv_ceiling_ms", lambda a, b: a <= b,
     "the dV budget selects designs of a search to the ceiling, so it cannot exceed the ceiling"),
    ("impulsive.tof_max_days", "impulsive.search_tof_ceiling_days", lambda a, b: a <= b,
     "the TOF limit selects designs of a search to the ceiling, so it cannot exceed the ceiling"),
    ("impulsive.tof_max_days", ("impulsive.tof_levels_days", "impulsive.search_tof_ceiling_days"),
     lambda a, b: any(x <= a + 1e-9 for x in list(b[0]) + [b[1]]),
     "the TOF limit is answered at the longest searched level not above it (impulsive.tof_levels_days and the "
     "ceiling search_tof_ceiling_days): add a level <= tof_max_days"),
    ("low_thrust.dv_budget_ms", "low_thrust.search_dv_ceiling_ms", lambda a, b: a <= b,
     "the low-thrust propellant budget filters the rows of a search flown down to the ceiling's dry mass, so it "
     "cannot exceed the ceiling"),
    ("window.start_utc", "window.end_utc", lambda a, b: a < b, "the window must end after it starts"),
    ("mass.flyby.fit.log10_min", "mass.flyby.fit.log10_max", lambda a, b: a < b,
     "the mass fit's lower log10 bound must be below its upper bound"),
    ("navigation.dv_max_analysed_ms", "navigation.dv_budget_ms", lambda a, b: a < b,
     "analysed asteroids must leave some of the dV budget for TCMs (02 section 2: <= 75 of 80 m/s)"),
    ("navigation.dv_max_analysed_ms", "navigation.scenarios.dv_budget_ms", lambda a, b: all(a < x for x in b),
     "every scenario budget must exceed the analysed nominal dV"),
    ("navigation.dv_max_analysed_ms", "navigation.scenarios.thruster_dv_budget_ms", lambda a, b: all(a < x for x in b),
     "every thruster-scenario budget must exceed the analysed nominal dV"),
    ("navigation.scenarios.thruster_pct", "navigation.scenarios.thruster_dv_budget_ms", lambda a, b: not a or len(b) > 0,
     "thruster accuracies need at least one budget to be tried at"),
    ("navigation.grid_min", "navigation.phase2_every_min", lambda a, b: b >= a,
     "relative-navigation observations cannot be denser than the STM grid"),
    ("tours.initial_orbits.r_min_au", "tours.initial_orbits.r_max_au", lambda a, b: a <= b,
     "the initial-orbit radius grid must not be empty"),
    ("tours.sequences.leg_min_days", "tours.sequences.leg_max_days", lambda a, b: a < b,
     "the shortest leg must be shorter than the longest"),
    ("tours.sequences.leg_max_days", "tours.sequences.tour_max_days", lambda a, b: a <= b,
     "a leg cannot be longer than the whole tour"),
    ("tours.sequences.diameter_min_m", "tours.sequences.large_min_m", lambda a, b: a <= b,
     "the 'large' threshold must not be below the smallest diameter searched"),
    ("tours.sequences.large_min_m", "tours.diameter_max_m", lambda a, b: a < b,
     "the 'large' threshold must be inside the tour population (D < tours.diameter_max_m)"),
    ("tours.reference_tour.transfer_days_min", "tours.reference_tour.transfer_days_max", lambda a, b: a <= b,
     "the Earth-to-initial-orbit transfer durations must not be empty"),
    ("mass.lidar.bin_ps", "mass.lidar.gate_ns", lambda a, b: a < b * 1e3, "the time bin must be shorter than the gate"),
    ("mass.flyby.masses_kg", "mass.flyby.fit.log10_min", lambda a, b: all(math.log10(m) > b for m in a),
     "every true mass must lie inside the fit's range (else the estimate is clipped to its edge)"),
    ("mass.flyby.masses_kg", "mass.flyby.fit.log10_max", lambda a, b: all(math.log10(m) < b for m in a),
     "every true mass must lie inside the fit's range (else the estimate is clipped to its edge)"),
]


def _cross(cfg: dict, jd: dict) -> list[str]:
    """The broken cross-field rules; a rule's second key may be a tuple of keys (the rule gets their values)."""
    errs = []
    for ka, kb, rule, what in CROSS_RULES:
        kbs = kb if isinstance(kb, tuple) else (kb,)
        a = jd.get(ka, _get(cfg, ka))
        bs = [jd.get(k, _get(cfg, k)) for k in kbs]
        if a is None or any(b is None for b in bs) or (ka in DATE_KEYS and ka not in jd) or \
                any(k in DATE_KEYS and k not in jd for k in kbs):
            continue
        try:
            ok = bool(rule(a, tuple(bs) if isinstance(kb, tuple) else bs[0]))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            others = " and ".join(f"'{k}' = {_get(cfg, k)!r}" for k in kbs)
            errs.append(f"config keys '{ka}' = {_get(cfg, ka)!r} and {others}: {what}")
    return errs


def _mu(cfg: dict) -> float:
    return GM_EMB / (GM_SUN + GM_EMB)


def _impulse_cap(cfg: dict) -> float:
    """One arc of the high-thrust engine on the CubeSat (m/s): thrust (mN) x arc (min) / mass (kg)."""
    return (_get(cfg, "spacecraft.cubesat.high_thrust.thrust_mn") * 1e-3 * _get(cfg, "refine.arc_min") * 60.0
            / _get(cfg, "spacecraft.cubesat.mass_kg"))


# keys that copy one spacecraft value: derived key -> the spacecraft key it takes
SPACECRAFT_KEYS = {
    "refine.mass_kg": "spacecraft.cubesat.mass_kg",
    "refine.thrust_max_mn": "spacecraft.cubesat.high_thrust.thrust_mn",
    "refine.isp_s": "spacecraft.cubesat.high_thrust.isp_s",
    "low_thrust.mass_kg": "spacecraft.cubesat.mass_kg",
    "low_thrust.isp_s": "spacecraft.cubesat.low_thrust.isp_s",
    "low_thrust.thrust_max_un": "spacecraft.cubesat.low_thrust.thrust_un",
    "tours.reference_tour.thrust_1au_mn": "spacecraft.tour.thrust_1au_mn",
    "tours.reference_tour.isp_s": "spacecraft.tour.isp_s",
    "tours.reference_tour.mass_kg": "spacecraft.tour.mass_kg",
    "tours.approach.reach.low_thrust_1au_mn": "spacecraft.tour.thrust_1au_mn",
    "tours.approach.reach.low_isp_s": "spacecraft.tour.isp_s",
    "tours.approach.reach.mass_kg": "spacecraft.tour.mass_kg",
}

# every derived key: (value from the configuration, what it is derived from)
DERIVED = {
    "cr3bp.mu": (_mu, "the DE421 GMs, GM_EMB / (GM_Sun + GM_EMB)"),
    "refine.impulse_cap_ms": (_impulse_cap, "spacecraft.cubesat.high_thrust.thrust_mn x refine.arc_min / "
                                            "spacecraft.cubesat.mass_kg"),
    **{k: ((lambda c, src=src: _get(c, src)), src) for k, src in SPACECRAFT_KEYS.items()},
}


def _derive(cfg: dict) -> list[str]:
    """Fill every derived key; a key already present must hold its derived value (relative 1e-12)."""
    msgs = []
    for key, (fn, source) in DERIVED.items():
        v = fn(cfg)
        *parents, leaf = key.split(".")
        node = cfg
        for p in parents:
            node = node.setdefault(p, {})
        have = node.get(leaf)
        if leaf in node and not (isinstance(have, (int, float)) and not isinstance(have, bool)
                                 and math.isclose(float(have), float(v), rel_tol=1e-12, abs_tol=0.0)):
            msgs.append(f"config key '{key}': derived from {source} (= {v!r}), not set by hand; found {have!r} - "
                        f"remove it or change {source.split(' ')[0]}")
            continue
        node[leaf] = v
    return msgs


def validate_config(config: dict) -> dict:
    """Validate in place (filling schema defaults); raise ConfigError naming every bad key.

    Strings where the schema wants a number, integer or boolean are converted first when they parse (the
    form Snakemake's command-line ``--config`` delivers nested values in)."""
    if not isinstance(config, dict):
        raise ConfigError("config must be a mapping")
    _coerce_strings(config, schema())
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    msgs = [_describe(e) for e in errors] + _non_finite(config)
    if not msgs:
        msgs = _derive(config)
    if not msgs:
        _fill_defaults(config, schema())   # the cross-field rules see the keys a configuration leaves to defaults
        jd, date_errs = _dates(config)
        msgs = date_errs + _cross(config, jd)
    if msgs:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(dict.fromkeys(msgs)))
    _fill_defaults(config, schema())
    return config


def merge(base: dict, overlay: dict) -> dict:
    """``base`` updated key by key with ``overlay`` (nested mappings merged, everything else - lists too -
    replaced), as Snakemake merges a second ``--configfile``; neither argument is modified."""
    import copy

    out = copy.deepcopy(base)
    for k, v in (overlay or {}).items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def load_overlay(overlay: str | Path, base: str | Path | None = None) -> dict:
    """The validated configuration ``base`` (default ``config/config.yaml``) with ``overlay`` merged in, e.g.
    the test configuration ``tests/config/config.yaml``."""
    b = yaml.safe_load(Path(base or DEFAULT_CONFIG).read_text())
    try:
        o = yaml.safe_load(Path(overlay).read_text()) or {}
    except FileNotFoundError:
        raise ConfigError(f"config overlay not found: {overlay}") from None
    try:
        return validate_config(merge(b, o))
    except ConfigError as exc:
        raise ConfigError(f"{overlay} over {base or DEFAULT_CONFIG}: {exc}") from None


def load_config(path: str | Path | None = None) -> dict:
    p = Path(path) if path else DEFAULT_CONFIG
    try:
        cfg = yaml.safe_load(p.read_text())
    except FileNotFoundError:
        raise ConfigError(f"config file not found: {p}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML: {exc}") from None
    try:
        return validate_config(cfg)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None


def reference_markdown() -> str:
    """The configuration reference: every key of the schema with its default (``config/config.yaml``), type,
    bounds and description, as a Markdown table (``config/README.md`` is this, regenerated by
    ``neoflyby config-doc --write config/README.md``; a test keeps it current)."""
    cfg = yaml.safe_load(DEFAULT_CONFIG.read_text())

    def bounds(n):
        lo = f"> {n['exclusiveMinimum']:g}" if "exclusiveMinimum" in n else (
            f">= {n['minimum']:g}" if "minimum" in n else "")
        hi = f"< {n['exclusiveMaximum']:g}" if "exclusiveMaximum" in n else (
            f"<= {n['maximum']:g}" if "maximum" in n else "")
        return ", ".join(x for x in (lo, hi) if x)

    def cell(v):
        return str(v).replace("|", "\\|").replace("\n", " ")

    rows = ["# Configuration reference", "",
            "Generated from `workflow/neoflyby/data/config.schema.json` and the defaults of `config/config.yaml` by",
            "`neoflyby config-doc --write config/README.md`; do not edit by hand. Units are in the key names and the",
            "descriptions. Cross-field rules (checked at start-up): see `neoflyby.config.CROSS_RULES`.", "",
            "| key | default | type | bounds | meaning |", "|---|---|---|---|---|"]

    def walk(node, path, val):
        for k, sub in node.get("properties", {}).items():
            key = ".".join(path + [k])
            v = val.get(k) if isinstance(val, dict) else None
            t = sub.get("type", "enum" if "enum" in sub else "")
            if t == "object":
                rows.append(f"| **{key}** | | | | {cell(sub.get('description', ''))} |")
                walk(sub, path + [k], v)
                continue
            b = bounds(sub.get("items", {}) if t == "array" else sub)
            if "enum" in sub:
                b = "one of " + ", ".join(map(str, sub["enum"]))
            elif t == "array" and "enum" in sub.get("items", {}):
                b = "each one of " + ", ".join(map(str, sub["items"]["enum"]))
            shown = json.dumps(v) if v is not None else json.dumps(sub.get("default"))
            rows.append(f"| `{key}` | `{cell(shown)}` | {t} | {cell(b)} | {cell(sub.get('description', ''))} |")

    walk(schema(), [], cfg)
    return "\n".join(rows) + "\n"
