"""`eneat render`: a champion walking, as a GIF (or MP4 with imageio-ffmpeg), headless.

The frames are taken from the replay itself (`rollout_gymnasium` with the champion's own
episode and seed, watched through its `on_step` hook), so the video is the evaluated
episode, not a look-alike; the replayed fitness is returned to show it. The camera is
Walker2d's default, which tracks the torso.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from ..neat.champion import read_champion
from ..neat.config import ConfigError


def render_champion(champion_path: str | Path, out: str | Path, fps: int = 25,
                    max_frames: int = 125, width: int = 320, height: int = 240) -> dict:
    """Write the video; returns {'frames', 'steps', 'fitness', 'recorded_fitness'}."""
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise ConfigError(f"{out}: the output must be a .gif or an .mp4")
    if fps < 1 or max_frames < 1 or width < 16 or height < 16:
        raise ConfigError("fps and max-frames must be >= 1, width and height >= 16")
    os.environ.setdefault("MUJOCO_GL", "egl")   # headless; read when mujoco is imported
    import gymnasium
    from PIL import Image, ImageDraw

    from ..sim.rollout import champion_episode, rollout_gymnasium

    champ = read_champion(champion_path)
    episode, seed = champion_episode(champ, str(champion_path))
    env = gymnasium.make(episode.env_id, **episode.gym_kwargs(), render_mode="rgb_array",
                         width=width, height=height)
    # One frame every `stride` control steps plays the episode at real speed.
    stride = max(1, round(1.0 / (env.unwrapped.dt * fps)))
    frames: list[Image.Image] = []
    x_start = [0.0]

    def capture(env, steps: int) -> None:
        x = float(env.unwrapped.data.qpos[0])
        if steps == 0:
            x_start[0] = x
        if steps % stride or len(frames) >= max_frames:
            return
        image = Image.fromarray(env.render())
        ImageDraw.Draw(image).text(
            (6, 6), f"step {steps}  distance {x - x_start[0]:.2f} m", fill=(255, 255, 255),
            stroke_width=2, stroke_fill=(0, 0, 0))
        frames.append(image)

    try:
        result = rollout_gymnasium(champ.genome, seed, episode, env=env, on_step=capture)
    finally:
        env.close()
    _write(out, frames, fps)
    return {"frames": len(frames), "steps": int(result.metrics.get("steps", 0)),
            "fitness": result.fitness, "recorded_fitness": champ.fitness,
            "distance": result.metrics.get("distance", math.nan)}


def _write(out: Path, frames, fps: int) -> None:
    from PIL import Image

    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".gif":
        # 64 colours without dithering: the checker floor stays flat, the file small.
        small = [f.quantize(64, dither=Image.Dither.NONE) for f in frames]
        small[0].save(out, save_all=True, append_images=small[1:], loop=0,
                      duration=round(1000 / fps), optimize=True)
        return
    try:
        import imageio.v3 as iio
        import imageio_ffmpeg  # noqa: F401
    except ImportError as exc:
        raise ConfigError("MP4 needs imageio-ffmpeg (pip install imageio-ffmpeg); "
                          "write a .gif instead") from exc
    import numpy as np
    iio.imwrite(out, np.stack([np.asarray(f) for f in frames]), fps=fps)
