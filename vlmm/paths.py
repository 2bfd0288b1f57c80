"""Every path the library, notebooks and Makefile use, from one place.

``VLMM_FIGURES`` and ``VLMM_DATA`` override where figures and synthetic data
go; ``make test`` points ``VLMM_FIGURES`` at a scratch folder so that strict
nbval never writes over the committed figures.
"""
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = Path(os.environ.get("VLMM_FIGURES", ROOT / "figures"))
DATA = Path(os.environ.get("VLMM_DATA", ROOT / "synthetic_data"))
NOTEBOOKS = ROOT / "notebooks"
PAPER_FIGURES = ROOT / "figures"
