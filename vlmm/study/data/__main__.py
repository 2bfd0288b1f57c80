"""``python -m vlmm.study.data`` (``make data``): generate the synthetic data sets and fetch the real ones."""
import sys

from .datasets import main

sys.exit(main())
