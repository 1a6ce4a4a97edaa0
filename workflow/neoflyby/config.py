"""Configuration loading and validation against the JSON schema.

The schema lives at ``workflow/schemas/config.schema.json`` (the Snakefile
and the CLI both validate with it). Errors name the key path and what was
expected, e.g. ``config key 'targets.h_mx': unknown key``.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import jsonschema
import yaml

SCHEMA_PATH = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.json"
DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "config" / "config.yaml"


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


def _coerce_strings(node, sch: dict) -> None:
    """Snakemake's ``--config 'stage={key: 90}'`` delivers nested values as strings: turn a string into the
    number/integer/boolean the schema asks for when it parses as one (anything else is left for the validator)."""
    if not isinstance(node, dict):
        return
    for key, sub in sch.get("properties", {}).items():
        if key not in node:
            continue
        v, t = node[key], sub.get("type")
        if isinstance(v, str):
            try:
                if t == "number":
                    node[key] = float(v)
                elif t == "integer" and v.strip().lstrip("+-").isdigit():
                    node[key] = int(v)
                elif t == "boolean" and v.strip().lower() in ("true", "false"):
                    node[key] = v.strip().lower() == "true"
                elif t == "array" and v.strip().startswith("["):
                    node[key] = yaml.safe_load(v)
            except ValueError:
                pass
        elif isinstance(v, dict) and t == "object":
            _coerce_strings(v, sub)


def validate_config(config: dict) -> dict:
    """Validate in place (filling schema defaults); raise ConfigError naming every bad key.

    Strings where the schema wants a number, integer or boolean are converted first when they parse (the
    form Snakemake's command-line ``--config`` delivers nested values in)."""
    if not isinstance(config, dict):
        raise ConfigError("config must be a mapping")
    _coerce_strings(config, schema())
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(config), key=lambda e: list(e.absolute_path))
    if errors:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(_describe(e) for e in errors))
    _fill_defaults(config, schema())
    return config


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
