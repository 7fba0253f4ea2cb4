"""Config: presets load, bad values get errors that name key, value and what is allowed."""
from pathlib import Path

import pytest

from eneat_ros.neat.config import ConfigError, NeatConfig, read_parameter_file

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"


def test_defaults_are_neat_python_canonical_values():
    c = NeatConfig()
    assert (c.node_add_prob, c.node_delete_prob, c.conn_add_prob, c.conn_delete_prob) == \
        (0.2, 0.2, 0.5, 0.5)
    assert (c.survival_threshold, c.elitism, c.compatibility_threshold) == (0.2, 2, 3.0)


@pytest.mark.parametrize("mapping, message", [
    ({"population_size": 1}, r"population_size = 1: out of range, allowed \[2, inf\]"),
    ({"node_add_prob": 1.5}, r"node_add_prob = 1.5: out of range, allowed \[0.0, 1.0\]"),
    ({"strategy": "cmaes"}, r"strategy = 'cmaes': unknown \['cmaes'\]; allowed: \['eneat', 'neat'\]"),
    ({"activation_options": ["clamped", "swish"]}, r"unknown \['swish'\]"),
    ({"activation_default": "swish"}, r"activation_default = 'swish'"),
    ({"population_size": "200"}, r"population_size = '200': expected an integer"),
    ({"population_size": 200.5}, r"expected an integer"),
    ({"weight_mutate_rate": True}, r"expected a number"),
    ({"pop_size": 200}, r"unknown key\(s\) \['pop_size'\]"),
    ({"weight_min_value": 5.0, "weight_max_value": 1.0}, r"weight_min_value \(5.0\) is greater"),
    ({"activation_options": []}, r"activation_options: empty"),
    ({"max_stagnation": float("nan")}, r"expected an integer"),
    ({"compatibility_threshold": float("nan")}, r"not a number"),
])
def test_invalid_config_is_explained(mapping, message):
    with pytest.raises(ConfigError, match=message):
        NeatConfig.from_mapping(mapping)


def test_ros_parameter_file_form_is_read(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("evolver:\n  ros__parameters:\n    population_size: 12\n    strategy: neat\n")
    assert NeatConfig.from_mapping(read_parameter_file(p)).population_size == 12


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        read_parameter_file(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        read_parameter_file(bad)
