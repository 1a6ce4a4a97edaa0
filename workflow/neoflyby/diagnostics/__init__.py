"""Rerunnable diagnoses of differences between the pipeline and the studies (issue: reproduction).

Each module has a ``main()`` and runs as ``python -m neoflyby.diagnostics.<name> --help``;
it reads a finished run's artifacts and prints figures, it never writes into ``results/``.
"""

import argparse as _argparse
import sys as _sys
from pathlib import Path as _Path


def parser(doc: str) -> _argparse.ArgumentParser:
    """Argument parser of a diagnosis: its docstring's first paragraph, ``--results`` and ``--config``."""
    ap = _argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--results", type=_Path, default=_Path("results"), help="a finished run's results/ folder")
    ap.add_argument("--config", type=_Path, default=_Path("config/config.yaml"), help="the run's configuration")
    return ap


def missing(name: str, paths, stage: str) -> bool:
    """Print one line naming the first missing artifact (and the stage to run); True when one is missing."""
    for f in paths:
        if not _Path(f).exists():
            print(f"{name}: {f} is missing; run the pipeline up to the {stage} stage first", file=_sys.stderr)
            return True
    return False
