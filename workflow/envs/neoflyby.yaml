# Software environment of every rule (used with --use-conda / --sdm conda).
# The project installs with pip from pyproject.toml; this env wraps that.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -c ../../constraints.txt   # the versions the expected summary was made with
      - -e ../..
