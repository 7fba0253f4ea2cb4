"""`eneat train` and its run directory: resume, replay, bad input."""
import json
import subprocess
import sys

import pytest

from eneat_ros.neat.checkpoint import CheckpointError
from eneat_ros.neat.config import ConfigError
from eneat_ros.run_config import RunConfig
from eneat_ros.run_dir import RunDirectory, deterministic_stats
from eneat_ros.training import train
from ros_helpers import ROOT

PRESETS = sorted((ROOT / "config").glob("*.yaml"))


def small(**kw):
    """NC-eNEAT at a size that trains in seconds: short episodes, a small population."""
    return RunConfig.from_file(ROOT / "config" / "nc_eneat.yaml", population_size=24,
                               max_steps=150, **kw)


@pytest.mark.parametrize("preset", PRESETS, ids=lambda p: p.stem)
def test_every_preset_is_a_valid_run_config(preset):
    config = RunConfig.from_file(preset)
    assert config.neat.population_size == 200 and config.episode.max_steps == 5000


def test_unknown_keys_name_both_key_sets(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("population_size: 10\nmax_step: 100\n")
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['max_step'\].*episode keys"):
        RunConfig.from_file(bad)


def test_resume_gives_the_same_run_as_one_uninterrupted(tmp_path):
    straight = train(small(max_generations=6), RunDirectory(tmp_path / "a"), slots=8)
    train(small(max_generations=3), RunDirectory(tmp_path / "b"), slots=8)
    resumed = train(small(max_generations=6), RunDirectory(tmp_path / "b"), resume=True,
                    slots=8)
    assert resumed.champion == straight.champion
    a, b = RunDirectory(tmp_path / "a"), RunDirectory(tmp_path / "b")
    assert deterministic_stats(a.read_stats()) == deterministic_stats(b.read_stats())
    assert len(b.read_stats()) == 6
    assert a.champion().to_dict() == b.champion().to_dict()


def test_run_directory_refuses_to_mix_runs(tmp_path):
    train(small(max_generations=1), RunDirectory(tmp_path), slots=8)
    with pytest.raises(ConfigError, match="already holds a run"):
        RunDirectory(tmp_path).open(small(max_generations=2))
    with pytest.raises(ConfigError, match=r"population_size: 24 -> 30"):
        RunDirectory(tmp_path).open(RunConfig.from_file(
            ROOT / "config" / "nc_eneat.yaml", population_size=30, max_steps=150), resume=True)
    (tmp_path / "checkpoint.json").write_text('{"format": "eneat_ros/evolution-state", "vers')
    with pytest.raises(CheckpointError, match="truncated or not JSON"):
        RunDirectory(tmp_path).open(small(max_generations=2), resume=True)


def eneat(*args):
    return subprocess.run([sys.executable, "-m", "eneat_ros.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_cli_train_then_replay_agrees_exactly(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("population_size: 16\nmax_steps: 120\nnum_inputs: 17\n")
    run = eneat("train", "--config", str(config), "--generations", "2", "--run-dir",
                str(tmp_path / "run"), "--quiet", "--slots", "8")
    assert run.returncode == 0, run.stderr
    assert f"champion: {tmp_path / 'run' / 'champion.json'}" in run.stdout
    replay = eneat("replay", str(tmp_path / "run" / "champion.json"))
    assert replay.returncode == 0, replay.stdout + replay.stderr
    assert "identical" in replay.stdout and "DIFFERENT" not in replay.stdout
    # A doctored champion no longer replays to its record: exit 1, the difference shown.
    doc = json.loads((tmp_path / "run" / "champion.json").read_text())
    doc["metrics"]["steps"] += 1
    (tmp_path / "fake.json").write_text(json.dumps(doc))
    fake = eneat("replay", str(tmp_path / "fake.json"))
    assert fake.returncode == 1 and "DIFFERENT" in fake.stdout


@pytest.mark.parametrize("content, message", [
    ("{}", "not an eneat_ros champion"),
    ('{"format": "eneat_ros/champion", "version": 1, "genome": {"key": 1}, "fitness": 1}',
     "genome.num_inputs: missing"),
    ("[1, 2", "truncated or not JSON"),
])
def test_cli_replay_refuses_bad_champions(tmp_path, content, message):
    path = tmp_path / "champion.json"
    path.write_text(content)
    result = eneat("replay", str(path))
    assert result.returncode == 2 and message in result.stderr
    assert "Traceback" not in result.stderr


def test_cli_train_rejects_bad_config_before_running(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("population_size: 1\n")
    result = eneat("train", "--config", str(config), "--run-dir", str(tmp_path / "run"))
    assert result.returncode == 2 and "population_size = 1: out of range" in result.stderr
    assert not (tmp_path / "run").exists()
