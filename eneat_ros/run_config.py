"""A run's whole configuration: evolution keys, episode keys and the run seed, one flat set.

The same flat keys are the YAML presets in `config/`, the ROS parameters of the evolver, and
what `eneat train` records in a run directory. Each key belongs to exactly one of
`NeatConfig` and `EpisodeConfig`; a key that belongs to neither is an error that lists them.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .neat.config import ConfigError, NeatConfig, keys_of, read_parameter_file
from .sim.config import EpisodeConfig

# Keys that may change when a run is resumed: how long it runs, not what it computes.
STOP_KEYS = ("max_generations", "max_evaluations", "fitness_threshold")


@dataclass(frozen=True)
class RunConfig:
    neat: NeatConfig
    episode: EpisodeConfig
    seed: int = 0

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], where: str = "config") -> "RunConfig":
        if not isinstance(mapping, Mapping):
            raise ConfigError(f"{where}: expected a mapping of keys")
        neat_keys, episode_keys = keys_of(NeatConfig), keys_of(EpisodeConfig)
        unknown = sorted(k for k in mapping if k not in neat_keys and k not in episode_keys
                         and k != "seed")
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {unknown}; evolution keys: "
                              f"{sorted(neat_keys)}; episode keys: {sorted(episode_keys)}; "
                              "and seed")
        seed = mapping.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(f"{where}: seed = {seed!r}: expected an integer >= 0")
        return cls(
            NeatConfig.from_mapping({k: v for k, v in mapping.items() if k in neat_keys}, where),
            EpisodeConfig.from_mapping({k: v for k, v in mapping.items() if k in episode_keys},
                                       where),
            seed)

    @classmethod
    def from_file(cls, path: str | Path, **overrides: Any) -> "RunConfig":
        """Load a preset (flat or ROS parameter file), then apply non-None overrides."""
        mapping = read_parameter_file(path)
        mapping.update({k: v for k, v in overrides.items() if v is not None})
        return cls.from_mapping(mapping, str(path))

    def to_mapping(self) -> dict[str, Any]:
        return {**self.neat.to_mapping(), **self.episode.to_mapping(), "seed": self.seed}

    def with_stop(self, other: "RunConfig") -> "RunConfig":
        """This config with `other`'s stopping condition."""
        return dataclasses.replace(self, neat=dataclasses.replace(
            self.neat, **{k: getattr(other.neat, k) for k in STOP_KEYS}))

    def differences(self, other: "RunConfig") -> list[str]:
        """Keys (stopping condition aside) whose values differ."""
        a, b = self.to_mapping(), other.to_mapping()
        return sorted(k for k in a if k not in STOP_KEYS and a[k] != b[k])
