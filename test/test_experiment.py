"""`eneat experiment` end to end on the smoke budget: the reports, the figures, resuming,
refusing a different experiment, a failed trial."""
import csv
import dataclasses
import json
import shutil
import subprocess
import sys

import pytest

from eneat_ros.experiment import figures, report
from eneat_ros.experiment.runner import Manifest, run_trial, trials_of
from ros_helpers import ROOT

ALGORITHMS = "nc_eneat,cc_eneat,nc_neat"
LABELS = ["NC-eNEAT", "CC-eNEAT", "NC-NEAT"]
PNG = b"\x89PNG\r\n\x1a\n"


def eneat(*args):
    return subprocess.run([sys.executable, "-m", "eneat_ros.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def experiment(out, *extra):
    return eneat("experiment", "--algorithms", ALGORITHMS, "--trials", "2", "--budget",
                 "smoke", "--out", str(out), "--jobs", "2", "--quiet", *extra)


MANIFEST = Manifest(tuple(ALGORITHMS.split(",")), 2, "smoke")


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "smoke"
    run = experiment(out)
    assert run.returncode == 0, run.stderr
    return out


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_table1_has_a_row_per_algorithm_with_the_papers_columns(done):
    table = rows(done / "table1.csv")
    assert [r["algorithm"] for r in table] == LABELS
    for r in table:
        assert r["trials"] == "2"
        for k in ("fitness", "diversity"):
            mean, std, best = (float(r[f"{k}_{s}"]) for s in ("mean", "std", "best"))
            assert best >= mean and std >= 0
    md = (done / "table1.md").read_text()
    assert all(label in md for label in LABELS) and "Mann-Whitney" in md
    assert len(rows(done / "tests.csv")) == 3          # every pair
    assert json.loads((done / "experiment.json").read_text())["budget"] == "smoke"


def test_figure4_is_three_panels_and_valid_pngs(done):
    for name in ("figure4", *figures.PANELS):
        data = (done / f"{name}.png").read_bytes()
        assert data.startswith(PNG) and len(data) > 5000
    fig = figures.figure4(report.load(MANIFEST, done))
    assert len(fig.axes) == 3
    assert all(ax.has_data() for ax in fig.axes)


def test_effort_names_a_threshold_and_reductions(done):
    text = (done / "effort.md").read_text()
    assert "Threshold:" in text and "reduction_evaluations_pct" in text
    effort = report.effort(report.load(MANIFEST, done))
    assert min(r["reduction_evaluations_pct"] for r in effort["algorithms"].values()) == 0.0


def test_heldout_has_a_row_per_trial(done):
    held = rows(done / "heldout.csv")
    assert len(held) == 6
    for r in held:
        assert float(r["train_episode_steps_mean"]) >= 1
        assert float(r["gym_1000_gym_return_mean"]) == float(r["gym_1000_gym_return_mean"])
        assert int(r["steps_used"]) > 0


def test_resume_redoes_only_the_missing_work_and_gives_the_same_results(done, tmp_path):
    out = tmp_path / "smoke"
    shutil.copytree(done, out)
    trials = {t.label: t for t in trials_of(MANIFEST, out)}
    # One trial lost entirely; one stopped mid-run (a checkpoint, no result yet).
    shutil.rmtree(out / "nc_eneat" / "trial-1")
    half = trials["nc_neat/trial-0"]
    shutil.rmtree(half.path)
    short = dataclasses.replace(half.config, neat=dataclasses.replace(
        half.config.neat, max_evaluations=half.config.neat.max_evaluations // 2))
    assert "failed" not in run_trial(dataclasses.replace(half, config=short))
    (half.path / "result.json").unlink()
    untouched = out / "cc_eneat" / "trial-0" / "stats.jsonl"
    before = untouched.stat().st_mtime_ns
    run = experiment(out)
    assert run.returncode == 0, run.stderr
    assert untouched.stat().st_mtime_ns == before
    for name in ("table1.csv", "heldout.csv", "tests.csv"):
        assert (out / name).read_text() == (done / name).read_text(), name
    for label in ("nc_eneat/trial-1", "nc_neat/trial-0"):
        assert (out / label / "steps.jsonl").read_text() == \
            (done / label / "steps.jsonl").read_text()


def test_a_different_experiment_in_the_same_dir_is_refused(done):
    run = eneat("experiment", "--algorithms", ALGORITHMS, "--trials", "3", "--budget",
                "smoke", "--out", str(done), "--quiet")
    assert run.returncode == 2
    assert "different experiment" in run.stderr and "trials: 2 -> 3" in run.stderr
    assert not (done / "nc_eneat" / "trial-2").exists()


@pytest.mark.parametrize("args, message", [
    (("--algorithms", "nc_eneat,xx"), "unknown algorithm 'xx'"),
    (("--budget", "huge"), "unknown budget 'huge'"),
])
def test_unknown_names_are_refused_before_anything_runs(tmp_path, args, message):
    base = {"--algorithms": ALGORITHMS, "--budget": "smoke"}
    base.update(dict(zip(args[::2], args[1::2])))
    run = eneat("experiment", *[x for kv in base.items() for x in kv], "--out",
                str(tmp_path / "x"), "--quiet")
    assert run.returncode == 2 and message in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_failed_trial_is_reported_and_the_tables_still_come_out(done, tmp_path):
    out = tmp_path / "smoke"
    shutil.copytree(done, out)
    broken = out / "cc_eneat" / "trial-1"
    (broken / "result.json").unlink()
    (broken / "checkpoint.json").write_text("{not json")
    run = experiment(out)
    assert run.returncode == 1
    assert "cc_eneat/trial-1 failed" in run.stderr + run.stdout
    assert "FAILED cc_eneat/trial-1" in (out / "table1.md").read_text()
    table = {r["algorithm"]: r for r in rows(out / "table1.csv")}
    assert table["CC-eNEAT"]["trials"] == "1" and table["NC-eNEAT"]["trials"] == "2"
    assert len(rows(out / "heldout.csv")) == 5


def test_gym_reward_reports_return_against_steps(tmp_path):
    out = tmp_path / "gym"
    run = eneat("experiment", "--algorithms", "nc_eneat,nc_neat", "--trials", "1",
                "--budget", "smoke", "--reward", "gym", "--out", str(out), "--quiet")
    assert run.returncode == 0, run.stderr
    assert "reward: gym" in (out / "nc_neat" / "trial-0" / "config.yaml").read_text()
    held = rows(out / "heldout.csv")
    assert [r["algorithm"] for r in held] == ["NC-eNEAT", "NC-NEAT"]
    assert all(int(r["steps_used"]) > 0 for r in held)
    assert "OpenAI ES" in (out / "heldout.md").read_text()
    assert (out / "return_vs_steps.png").read_bytes().startswith(PNG)
