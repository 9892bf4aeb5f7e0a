# Software of every rule for `snakemake --use-conda` (the jobs put this source tree first
# on PYTHONPATH); without --use-conda the jobs use the interpreter running snakemake.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - numpy>=1.26
  - scipy>=1.11
  - numba>=0.59
  - h5py>=3.9
  - pyyaml>=6
  - tqdm>=4.66
  - matplotlib>=3.8
  - pip
  - pip:
      - pypardiso>=0.4.6
