"""LS-SVM regression (paper eq. 14-20): exact solver, fixed-size variant and (C, sigma) tuning."""

from .fixed_size import FixedSizeLSSVR
from .lssvr import LSSVR
from .tuning import tune

__all__ = ["FixedSizeLSSVR", "LSSVR", "tune"]
