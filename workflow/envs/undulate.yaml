# Software of every job (used with `snakemake --use-conda`; the default run uses the active
# environment, where `pip install -e ".[pipeline]"` installed the same packages).
channels:
  - conda-forge
dependencies:
  - python>=3.10
  - numpy>=1.24
  - scipy>=1.10
  - xarray>=2023.1
  - netcdf4>=1.6
  - matplotlib>=3.7
  - seaborn>=0.13
  - contourpy>=1.0
  - pip
  - pip:
      - --editable=../..
