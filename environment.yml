# For conda and Binder users. `make` does not use this file: it builds .venv
# from requirements.txt with pip, which is all a machine with Python 3.11 needs.
name: vlmm
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements.txt
      - -e .
