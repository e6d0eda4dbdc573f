"""Generate the site scans of the terrain examples: ``pipe.stl`` (metres) and ``ridge.png``.

    python examples/make_terrain.py          # rewrites both files next to this script

``pipe.stl`` is a pipe lying across the site and a few rocks of rubble, in metres; ``examples/pipe.yaml`` scales it by 10 (one lattice unit is 10 cm).
``ridge.png`` is a grayscale heightmap of a ridge with a pass; ``examples/terrain.yaml``
reads it at 0.02 cells per grey level. The output is the same on every run (seeded), and
a test checks that the committed files are what this script writes.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

HERE = Path(__file__).resolve().parent
SEED = 10


def pipe_site() -> trimesh.Trimesh:
    """A hollow pipe (outer radius 14 cm, wall 4 cm) lying along y, its axis 0.9 m from the
    site's west edge, longer than the site; and three rocks of rubble around it."""
    pipe = trimesh.creation.annulus(r_min=0.1, r_max=0.14, height=0.9, sections=96)
    pipe.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    pipe.apply_translation([0.9, 0.25, 0.14])
    rng = np.random.default_rng(SEED)
    rocks = []
    for centre, radius in (((0.55, 0.42, 0.0), 0.07), ((0.3, 0.47, 0.0), 0.05), ((1.17, 0.05, 0.0), 0.06)):
        directions = rng.normal(size=(40, 3))
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        points = directions * radius * rng.uniform(0.7, 1.0, size=(40, 1)) * [1.3, 1.0, 0.8]
        rocks.append(trimesh.convex.convex_hull(points + centre))
    return trimesh.util.concatenate([pipe, *rocks])


def ridge_heights() -> np.ndarray:
    """Heights in cells, indexed [x][y]: a ridge along y at x = 6.5 with a pass at y = 6.5."""
    x, y = np.meshgrid(np.arange(12, dtype=float), np.arange(10, dtype=float), indexing="ij")
    ridge = 4.2 * np.exp(-(((x - 6.5) / 1.3) ** 2))
    notch = np.clip((np.abs(y - 6.5) - 1.2) / 1.5, 0.0, 1.0) ** 2
    return np.where(ridge * notch > 0.3, ridge * notch, 0.0)


def ridge_png(heights: np.ndarray, cells_per_level: float = 0.02) -> bytes:
    """The heights as an 8-bit grayscale PNG: x along the columns, y up the image."""
    levels = np.round(heights / cells_per_level).astype(np.uint8)
    buffer = io.BytesIO()
    Image.fromarray(levels.T[::-1], mode="L").save(buffer, format="PNG")
    return buffer.getvalue()


def outputs() -> dict[str, bytes]:
    return {"pipe.stl": pipe_site().export(file_type="stl"), "ridge.png": ridge_png(ridge_heights())}


def main() -> int:
    for name, content in outputs().items():
        (HERE / name).write_bytes(content)
        print(f"wrote {HERE / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
