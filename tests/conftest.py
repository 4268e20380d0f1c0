"""Shared fixtures: the paper's canonical parameter sets (PyDy's models.py idea)."""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("PYTHONHASHSEED", "0")
ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # derive/ is importable in tests (sympy is a test dependency)

FIG17 = dict(delta=0.5e-4, eps=1e-4, beta=6e-4, kappa=1e8)
