"""Pictures of runs and champions: training curves (plot), the walking champion (render),
its network (draw)."""
