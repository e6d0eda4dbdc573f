# A pipe across a site, from a scan (examples/pipe.stl, metres; examples/make_terrain.py
# writes it): a hollow pipe of 28 cm lying along y across the whole room, and three rocks
# of rubble. One lattice unit is 10 cm (scale: 10). The robots cannot grip the pipe, so
# they climb a post, lay a beam over the pipe and hang down on the far side, to the target
# on the floor behind it.
#   inchworm plan examples/pipe.yaml --actions paper bridge --via fdr --time-limit 120
grid: [13, 6, 7]
robots: 6
apertures:
  - {at: [0, 0, 1], axis: x}
obstacles:
  - {mesh: pipe.stl, scale: 10}      # cell = point in metres * 10 + offset (default [0, 0, 0])
goal:
  reach: [11, 4, 0]
