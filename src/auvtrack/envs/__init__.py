"""Gymnasium environments (optional extra ``gym``: ``pip install "auvtrack[gym]"``).

Importing this package registers ``auvtrack/Tracking-v0`` (:class:`TrackingEnv`, and
:class:`TrackingVectorEnv` as its vector entry point) with Gymnasium::

    import gymnasium
    import auvtrack.envs  # noqa: F401  (registers the environment)
    env = gymnasium.make("auvtrack/Tracking-v0", scenario="paper")
    envs = gymnasium.make_vec("auvtrack/Tracking-v0", num_envs=64,
                              vectorization_mode="vector_entry_point", scenario="paper")

``gymnasium.make("auvtrack.envs:auvtrack/Tracking-v0")`` imports it for you. The package also
declares :func:`register_envs` as a ``gymnasium.envs`` entry point, which Gymnasium releases
that load plugin entry points call. Without Gymnasium installed, importing this package raises
:class:`auvtrack._optional.MissingExtraError` naming the extra.
"""

from __future__ import annotations

from auvtrack._optional import require

require("gymnasium", "gym", "the Gymnasium environment auvtrack.envs")

from auvtrack.envs.tracking import TrackingEnv  # noqa: E402
from auvtrack.envs.vector import TrackingVectorEnv  # noqa: E402

ENV_ID = "auvtrack/Tracking-v0"

__all__ = ["ENV_ID", "TrackingEnv", "TrackingVectorEnv", "register_envs"]


def register_envs() -> None:
    """Register ``auvtrack/Tracking-v0`` with Gymnasium (idempotent).

    Examples
    --------
    >>> import gymnasium
    >>> register_envs()
    >>> "auvtrack/Tracking-v0" in gymnasium.registry
    True
    """
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="auvtrack.envs.tracking:TrackingEnv",
                           vector_entry_point="auvtrack.envs.vector:TrackingVectorEnv")


register_envs()
