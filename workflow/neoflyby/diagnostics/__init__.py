"""Rerunnable diagnoses of differences between the pipeline and the studies (issue: reproduction).

Each module has a ``main()`` and runs as ``python -m neoflyby.diagnostics.<name> --help``;
it reads a finished run's artifacts and prints figures, it never writes into ``results/``.
"""
