"""auvtrack: trajectory-tracking control of AUVs with an adaptive LSSVM controller."""

__version__ = "0.1.0"
