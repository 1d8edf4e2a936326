"""Guidance: trajectories and the outer loop that turns position error into channel references."""

from auvtrack.guidance.outer_loop import ChannelReferences, GuidanceParams, guidance_references
from auvtrack.guidance.trajectory import (
    CirclePath,
    Trajectory,
    TrajectorySample,
    TrapezoidalSpeedProfile,
)

__all__ = ["ChannelReferences", "CirclePath", "GuidanceParams", "Trajectory", "TrajectorySample",
           "TrapezoidalSpeedProfile", "guidance_references"]
