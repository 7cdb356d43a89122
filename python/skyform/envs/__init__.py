"""Reinforcement-learning environments on skyform (needs gymnasium; pettingzoo for
``formation_v0``).

Importing this module registers the Gymnasium environment ``skyform/Tracking-v0`` (single:
``gymnasium.make("skyform/Tracking-v0")``; vectorised in one Rust call:
``gymnasium.make_vec("skyform/Tracking-v0", num_envs=N,
vectorization_mode="vector_entry_point")``). The PettingZoo environment is
``skyform.envs.formation_v0.parallel_env()``.
"""

import gymnasium

from .tracking import TrackingEnv, TrackingVectorEnv

if "skyform/Tracking-v0" not in gymnasium.registry:
    gymnasium.register(
        id="skyform/Tracking-v0",
        entry_point="skyform.envs.tracking:TrackingEnv",
        vector_entry_point="skyform.envs.tracking:TrackingVectorEnv",
    )

__all__ = ["TrackingEnv", "TrackingVectorEnv"]
