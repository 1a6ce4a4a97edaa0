import warnings
from pathlib import Path

import neoflyby  # noqa: F401  first: it pins the BLAS/SIMD kernels before numpy loads (neoflyby._cpu_kernels)

import numpy as np  # noqa: E402
import pytest

from neoflyby.config import load_config

ROOT = Path(__file__).resolve().parents[1]

warnings.filterwarnings("ignore", message=".*dubious year.*")


def catalog_path() -> Path:
    cfg = load_config()
    p = Path(cfg["data"]["catalog_path"])
    return p if p.is_absolute() else (ROOT / p)


@pytest.fixture(scope="session")
def catalog():
    from neoflyby.ingest.mpc import parse_catalog

    df, bad = parse_catalog(catalog_path())
    assert not bad
    return df


@pytest.fixture(scope="session")
def ctx():
    from neoflyby.dynamics import nbody

    return nbody.make_context()


def state_of(catalog, query):
    from neoflyby.ingest.mpc import find_asteroid
    from neoflyby.ingest.stage import epoch_states

    row = find_asteroid(catalog, query)
    et0, S = epoch_states(catalog[catalog["designation"] == row["designation"]])
    return float(et0[0]), S[0], row


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
