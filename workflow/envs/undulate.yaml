# Software of every job (used with `snakemake --use-conda`; the default run uses the active
# environment, installed from the same lock by the README's commands). Python and pip come from
# conda-forge; every Python package is pinned to the exact version of the tested environment by
# requirements.lock (paths are relative to this file).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements.lock
      - --editable=../..
