# A ridge across the site with a pass, from a grayscale heightmap (examples/ridge.png;
# examples/make_terrain.py writes it): 0.02 cells per grey level, x along the image's
# columns, y up the image. The robots lay their line on the floor through the pass to
# reach the target behind the ridge.
#   inchworm plan examples/terrain.yaml --via fdr --time-limit 120
grid: [12, 10, 5]
robots: 8
apertures:
  - {at: [0, 1, 1], axis: x}
obstacles:
  - {heightmap: ridge.png, scale: 0.02}   # lattice points with z < height are obstacles
goal:
  reach: [10, 2, 0]
