"""``render_mode="rgb_array"``: the track, the vehicles and the last step's links, via matplotlib.

Members are drawn as coloured dots with their names (the deciding ones ringed), background
vehicles as grey squares; each frame between members that ended during the last step is a line,
solid green if delivered, dashed red if lost. Drawn on an Agg canvas (no display needed).
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import NDArray

from cosim.gym.episode import Episode
from cosim.gym.world import WithParked

SIZE_PX = (480, 400)


def draw(
    episode: Episode,
    links: list[tuple[int, int, bool]],
    highlight: tuple[int, ...] = (),
    size_px: tuple[int, int] = SIZE_PX,
) -> NDArray[np.uint8]:
    """Render ``episode`` now as an RGB array of shape (height, width, 3)."""
    dpi = 80
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    world = episode.sim.world
    inner = world.inner if isinstance(world, WithParked) else world
    track = getattr(inner, "track", None)
    if track is not None:
        arc = np.linspace(0.0, track.length_m, 400)
        x, y, _, _ = track.poses_at(arc)
        ax.plot(x, y, color="0.75", lw=6, solid_capstyle="round", zorder=1, label="track")
    positions = world.positions_m()
    m = episode.members
    if positions.shape[0] > m:
        ax.scatter(
            positions[m:, 0],
            positions[m:, 1],
            marker="s",
            s=14,
            color="0.55",
            label="background",
            zorder=2,
        )
    drawn: set[tuple[int, int, bool]] = set()
    for sender, receiver, delivered in links:
        key = (sender, receiver, delivered)
        if key in drawn:
            continue
        drawn.add(key)
        a, b = positions[sender], positions[receiver]
        ax.plot(
            [a[0], b[0]],
            [a[1], b[1]],
            color="tab:green" if delivered else "tab:red",
            ls="-" if delivered else "--",
            lw=1.5,
            zorder=3,
            label="delivered" if delivered else "lost",
        )
    colours = ["tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive"]
    for i in range(m):
        ax.scatter(
            positions[i, 0],
            positions[i, 1],
            s=60,
            color=colours[i % len(colours)],
            zorder=4,
            edgecolors="black" if i in highlight else "none",
            linewidths=2,
        )
        ax.annotate(world.names[i], positions[i], textcoords="offset points", xytext=(5, 5))
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    if unique:
        fig.legend(unique.values(), unique.keys(), loc="lower center", ncols=len(unique))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"t = {episode.now_s:.1f} s")
    fig.subplots_adjust(bottom=0.2)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[..., :3])
