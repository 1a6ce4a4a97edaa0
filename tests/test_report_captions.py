"""Caption templates of the report: every configuration value a template names exists in the main config,
and the report of the test configuration's run uses every template (checked in test_workflow)."""
import string

import pytest

from neoflyby.config import load_config
from neoflyby.report.page import CaptionError, Page, load_captions

FIELDS = string.Formatter()


def _config_paths(template: str, cfg: dict):
    """(root, [keys]) of every placeholder whose root is a configuration section."""
    for _, name, _, _ in FIELDS.parse(template):
        if not name:
            continue
        root, _, rest = name.partition("[")
        if root in cfg:
            keys = [k.rstrip("]") for k in rest.split("[")] if rest else []
            yield root, keys


def test_every_config_value_named_by_a_caption_exists():
    cfg = load_config()
    caps = load_captions()
    assert len(caps) >= 30
    n = 0
    for name, text in caps.items():
        for root, keys in _config_paths(text, cfg):
            v = cfg[root]
            for k in keys:
                assert isinstance(v, dict) and k in v, f"caption {name!r}: config {root}{keys} does not exist"
                v = v[k]
            n += 1
    assert n >= 40


def test_a_missing_caption_or_field_is_an_error_naming_it(tmp_path):
    page = Page(tmp_path, cfg=load_config(), src="test")
    assert "m/s along" in page.cap("manifolds_xy")
    with pytest.raises(CaptionError, match="no caption named 'nope'"):
        page.cap("nope")
    with pytest.raises(CaptionError, match="'sigma3_histogram' needs 'n'"):
        page.cap("sigma3_histogram", model="x", method="y", median_km=1.0)
