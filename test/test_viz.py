"""`eneat plot`, `eneat render`, `eneat draw` on a run trained in seconds."""
import subprocess
import sys

import pytest
from PIL import Image

from eneat_ros.neat.champion import read_champion
from eneat_ros.run_config import RunConfig
from eneat_ros.run_dir import RunDirectory
from eneat_ros.training import train
from eneat_ros.viz.draw import depths
from ros_helpers import ROOT

PNG = b"\x89PNG\r\n\x1a\n"


def eneat(*args):
    return subprocess.run([sys.executable, "-m", "eneat_ros.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("viz") / "run"
    config = RunConfig.from_file(ROOT / "config" / "cc_eneat.yaml", population_size=16,
                                 max_steps=100, max_generations=4)
    train(config, RunDirectory(path), slots=8, threads=1)
    return path


def test_plot_writes_a_png(run, tmp_path):
    out = tmp_path / "plot.png"
    done = eneat("plot", str(run), "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes().startswith(PNG) and Image.open(out).size[0] >= 400


def test_draw_writes_a_png_with_outputs_deepest(run, tmp_path):
    out = tmp_path / "net.png"
    done = eneat("draw", str(run / "champion.json"), "-o", str(out))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes().startswith(PNG)
    genome = read_champion(run / "champion.json").genome
    d = depths(genome)
    assert all(d[i] == 0 for i in genome.input_ids)
    assert all(d[o] == max(d.values()) for o in genome.output_ids)


def test_render_writes_a_gif_of_the_replayed_episode(run, tmp_path):
    out = tmp_path / "walk.gif"
    done = eneat("render", str(run / "champion.json"), "-o", str(out), "--fps", "125",
                 "--max-frames", "6", "--width", "96", "--height", "64")
    assert done.returncode == 0, done.stderr
    gif = Image.open(out)
    assert gif.format == "GIF" and gif.size == (96, 64) and gif.n_frames == 6
    recorded = read_champion(run / "champion.json").fitness
    assert f"fitness {recorded:.4f} (recorded {recorded:.4f})" in done.stdout


def test_render_refuses_other_formats(run, tmp_path):
    done = eneat("render", str(run / "champion.json"), "-o", str(tmp_path / "walk.avi"))
    assert done.returncode == 2 and ".gif" in done.stderr
