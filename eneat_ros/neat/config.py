"""Typed, validated configuration of the evolutionary algorithm.

Every key is a dataclass field whose metadata (description, range, choices) is the single
source for validation, for the YAML presets in `config/`, and for the ROS parameters the
evolver node declares. Keys and defaults follow neat-python's config names where neat-python
has the concept; the defaults are neat-python's, the paper's values live in `config/nc_*.yaml`.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from .activations import ACTIVATIONS, AGGREGATIONS


class ConfigError(ValueError):
    """An invalid configuration: names the key, the value and what is allowed."""


def param(default: Any, description: str, *, min: float | None = None,
          max: float | None = None, choices: tuple | None = None,
          allow_inf: bool = False) -> Any:
    """A config key: its default, a one-line description and its allowed values (numbers
    must be finite unless `allow_inf`)."""
    meta = {"description": description, "min": min, "max": max, "choices": choices,
            "allow_inf": allow_inf}
    if isinstance(default, (list, tuple)):
        return field(default_factory=lambda: tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


_ACTS = tuple(sorted(ACTIVATIONS))
_AGGS = tuple(sorted(AGGREGATIONS))


@dataclass(frozen=True)
class NeatConfig:
    # ----------------------------------------------------------------- run and population
    strategy: str = param("eneat", "reproduction: 'eneat' (elitist mu+lambda, the paper) or "
                          "'neat' (canonical mu,lambda as neat-python)", choices=("eneat", "neat"))
    population_size: int = param(150, "mu: genomes kept per generation", min=2)
    offspring_fraction: float = param(1.0, "eneat: lambda = round(offspring_fraction * mu) "
                                      "offspring bred per generation", min=0.01, max=10.0)
    max_generations: int = param(0, "stop after this many generations (0: no limit)", min=0)
    max_evaluations: int = param(0, "stop once this many evaluations are done (0: no limit)",
                                 min=0)
    fitness_threshold: float = param(math.inf, "stop when the best fitness reaches this "
                                     "(inf: never)", allow_inf=True)
    num_inputs: int = param(17, "network inputs (Walker2d observation: 17)", min=1)
    num_outputs: int = param(6, "network outputs (Walker2d actions: 6)", min=1)
    initial_connection_fraction: float = param(
        1.0, "fraction of input->output connections each initial genome gets, chosen at random "
        "(the paper: 0.5; neat-python 'full': 1.0)", min=0.0, max=1.0)
    diversity_k: int = param(0, "k of the k-nearest-neighbour diversity (0: the population "
                             "size, as the paper)", min=0)
    # ----------------------------------------------------------------- structural mutation
    node_add_prob: float = param(0.2, "probability of splitting a connection with a new node",
                                 min=0.0, max=1.0)
    node_delete_prob: float = param(0.2, "probability of deleting a hidden node", min=0.0, max=1.0)
    conn_add_prob: float = param(0.5, "probability of adding a (feed-forward) connection",
                                 min=0.0, max=1.0)
    conn_delete_prob: float = param(0.5, "probability of deleting a connection", min=0.0, max=1.0)
    enabled_mutate_rate: float = param(0.01, "per-connection probability of toggling enabled",
                                       min=0.0, max=1.0)
    # ----------------------------------------------------------------- connection weights
    weight_init_mean: float = param(0.0, "mean of a new weight")
    weight_init_stdev: float = param(1.0, "stdev of a new weight", min=0.0)
    weight_min_value: float = param(-30.0, "weights are clamped to [min, max]")
    weight_max_value: float = param(30.0, "weights are clamped to [min, max]")
    weight_mutate_rate: float = param(0.8, "per-connection probability of a Gaussian perturbation",
                                      min=0.0, max=1.0)
    weight_mutate_power: float = param(0.5, "stdev of a weight perturbation", min=0.0)
    weight_replace_rate: float = param(0.1, "per-connection probability of a fresh weight",
                                       min=0.0, max=1.0)
    # ----------------------------------------------------------------- node bias
    bias_init_mean: float = param(0.0, "mean of a new bias")
    bias_init_stdev: float = param(1.0, "stdev of a new bias", min=0.0)
    bias_min_value: float = param(-30.0, "biases are clamped to [min, max]")
    bias_max_value: float = param(30.0, "biases are clamped to [min, max]")
    bias_mutate_rate: float = param(0.7, "per-node probability of a Gaussian perturbation",
                                    min=0.0, max=1.0)
    bias_mutate_power: float = param(0.5, "stdev of a bias perturbation", min=0.0)
    bias_replace_rate: float = param(0.1, "per-node probability of a fresh bias", min=0.0, max=1.0)
    # ----------------------------------------------------------------- node response
    response_init_mean: float = param(1.0, "mean of a new response (multiplier of the sum)")
    response_init_stdev: float = param(0.0, "stdev of a new response", min=0.0)
    response_min_value: float = param(-30.0, "responses are clamped to [min, max]")
    response_max_value: float = param(30.0, "responses are clamped to [min, max]")
    response_mutate_rate: float = param(0.0, "per-node probability of a Gaussian perturbation",
                                        min=0.0, max=1.0)
    response_mutate_power: float = param(0.0, "stdev of a response perturbation", min=0.0)
    response_replace_rate: float = param(0.0, "per-node probability of a fresh response",
                                         min=0.0, max=1.0)
    # ----------------------------------------------------------------- activation, aggregation
    activation_default: str = param("sigmoid", "activation of new nodes", choices=_ACTS)
    activation_options: tuple = param(("sigmoid",), "activations a mutation may choose",
                                      choices=_ACTS)
    activation_mutate_rate: float = param(0.0, "per-node probability of a new activation",
                                          min=0.0, max=1.0)
    aggregation_default: str = param("sum", "aggregation of new nodes", choices=_AGGS)
    aggregation_options: tuple = param(("sum",), "aggregations a mutation may choose",
                                       choices=_AGGS)
    aggregation_mutate_rate: float = param(0.0, "per-node probability of a new aggregation",
                                           min=0.0, max=1.0)
    # ----------------------------------------------------------------- speciation, stagnation
    compatibility_threshold: float = param(3.0, "genomes closer than this share a species",
                                           min=0.0)
    compatibility_disjoint_coefficient: float = param(1.0, "distance weight of disjoint and "
                                                      "excess genes", min=0.0)
    compatibility_weight_coefficient: float = param(0.5, "distance weight of attribute "
                                                    "differences of matching genes", min=0.0)
    species_fitness_func: str = param("max", "species fitness for stagnation: 'max' (the best "
                                      "member) or 'mean'", choices=("max", "mean"))
    max_stagnation: int = param(20, "Th_s: generations without improvement before a species "
                                "is removed", min=1)
    species_elitism: int = param(2, "this many best species are never removed as stagnant "
                                 "(the paper's minimum number of species)", min=0)
    min_species_size: int = param(2, "neat: least number of offspring a species is given",
                                  min=1)
    # ----------------------------------------------------------------- canonical NEAT (mu,lambda)
    elitism: int = param(2, "neat: best members of each species copied unchanged", min=0)
    survival_threshold: float = param(0.2, "neat: fraction of each species allowed to breed",
                                      min=0.0, max=1.0)
    # ----------------------------------------------------------------- eNEAT (mu+lambda)
    tournament_fraction: float = param(0.1, "eneat: e, tournament size as a fraction of the "
                                       "species", min=0.0, max=1.0)
    tournament_min_size: int = param(2, "eneat: least number of tournament entrants", min=1)
    selection_fraction: float = param(0.5, "eneat: T, best fraction of every species kept after "
                                      "merging parents and offspring", min=0.01, max=1.0)
    offspring_buffer_generations: int = param(1, "eneat: b, generations of offspring buffered "
                                              "before merging (1: plain mu+lambda)", min=1)

    def __post_init__(self) -> None:
        check_fields(self)
        for attr in ("weight", "bias", "response"):
            lo, hi = getattr(self, f"{attr}_min_value"), getattr(self, f"{attr}_max_value")
            if lo > hi:
                raise ConfigError(f"{attr}_min_value ({lo}) is greater than "
                                  f"{attr}_max_value ({hi})")
        for kind in ("activation", "aggregation"):
            opts = getattr(self, f"{kind}_options")
            if not opts:
                raise ConfigError(f"{kind}_options: empty; give at least one")
        if self.strategy == "eneat" and self.population_size < 2:
            raise ConfigError("population_size: eneat needs at least 2")

    @property
    def offspring_size(self) -> int:
        """lambda: offspring bred per eNEAT generation."""
        return max(1, round(self.offspring_fraction * self.population_size))

    # ----------------------------------------------------------------- loading
    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any], where: str = "config") -> "NeatConfig":
        """Build from a flat mapping; unknown keys are an error."""
        return build(cls, mapping, where)

    def to_mapping(self) -> dict[str, Any]:
        return to_mapping(self)


def keys_of(cls) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls)}


def build(cls, mapping: Mapping[str, Any], where: str = "config", *, strict: bool = True):
    """Instantiate config dataclass `cls` from `mapping`, coercing YAML values to the field
    types. With strict, a key `cls` does not know is an error (listing the known keys)."""
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys, got {type(mapping).__name__}")
    known = keys_of(cls)
    unknown = sorted(k for k in mapping if k not in known)
    if strict and unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}; known keys: {sorted(known)}")
    values = {k: _coerce(known[k], v, where) for k, v in mapping.items() if k in known}
    return cls(**values)


def to_mapping(config) -> dict[str, Any]:
    """Plain YAML/JSON-ready dict of a config dataclass (tuples become lists)."""
    return {f.name: (list(v) if isinstance(v := getattr(config, f.name), tuple) else v)
            for f in dataclasses.fields(config)}


def read_parameter_file(path: str | Path) -> dict[str, Any]:
    """Read a YAML config: either a flat mapping or a ROS 2 parameter file
    (`node_name: {ros__parameters: {...}}`, the form `--params-file` takes)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    nodes = [v for v in data.values() if isinstance(v, dict) and "ros__parameters" in v]
    if nodes:
        if len(nodes) != len(data):
            raise ConfigError(f"{path}: mixes ROS parameter sections with plain keys")
        merged: dict[str, Any] = {}
        for section in nodes:
            params = section["ros__parameters"]
            if not isinstance(params, dict):
                raise ConfigError(f"{path}: ros__parameters must be a mapping")
            merged.update(params)
        return merged
    return data


def _coerce(f: dataclasses.Field, value: Any, where: str) -> Any:
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    name = f"{where}: {f.name}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{name} = {value!r}: expected true or false")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not (isinstance(value, int) or
                                           (isinstance(value, float) and value.is_integer())):
            raise ConfigError(f"{name} = {value!r}: expected an integer")
        return int(value)
    if isinstance(default, float):
        if isinstance(value, str) and value.strip().lower() in ("inf", ".inf", "infinity"):
            return math.inf
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{name} = {value!r}: expected a number")
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{name} = {value!r}: expected a string")
        return value
    if isinstance(default, tuple):
        if isinstance(value, str):
            value = value.split()
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(f"{name} = {value!r}: expected a list of strings")
        return tuple(value)
    raise TypeError(f"unsupported config field type for {f.name}")


def check_fields(config) -> None:
    """Check every field of a config dataclass against its metadata (range, choices,
    finiteness); raises ConfigError naming the key, the value and what is allowed."""
    for f in dataclasses.fields(config):
        _check(f, getattr(config, f.name))


def _check(f: dataclasses.Field, value: Any) -> None:
    meta = f.metadata
    lo, hi, choices = meta.get("min"), meta.get("max"), meta.get("choices")
    if isinstance(value, float) and math.isnan(value):
        raise ConfigError(f"{f.name} = nan: not a number")
    if isinstance(value, float) and math.isinf(value) and not meta.get("allow_inf"):
        raise ConfigError(f"{f.name} = {value}: must be finite")
    if lo is not None and value < lo or hi is not None and value > hi:
        bounds = f"[{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        raise ConfigError(f"{f.name} = {value!r}: out of range, allowed {bounds}")
    if choices is not None:
        items = value if isinstance(value, tuple) else (value,)
        bad = [v for v in items if v not in choices]
        if bad:
            raise ConfigError(f"{f.name} = {value!r}: unknown {bad}; allowed: {list(choices)}")
