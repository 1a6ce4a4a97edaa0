"""Package data, read with :mod:`importlib.resources` (so an installed wheel carries it): the configuration
schema (``config.schema.json``, keys with descriptions and units), the report's caption templates
(``captions.yaml``), the studies' headline numbers of the reproduction table (``reproduction.yaml``) and the
default configuration (``config.yaml``; in a checkout a link to ``config/config.yaml``, the file Snakemake
reads and users edit)."""

from importlib.resources import as_file, files
from pathlib import Path


def path(name: str) -> Path:
    """A real filesystem path of the data file ``name`` (the package is installed as files, never zipped)."""
    with as_file(files(__name__) / name) as p:
        return Path(p)
