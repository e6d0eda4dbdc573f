# A bridge (the paper's Figure 7): a wall 3 thick and 5 high runs across the whole room
# (all of y); the target lies on the floor just past its far face. Robots cannot grip the
# wall, so the structure climbs a post, lays a beam across the post's top, crosses the
# wall at beam height and hangs a post down the far side.
#   inchworm plan examples/bridge.yaml --actions paper bridge --time-limit 120
grid: [13, 5, 7]
robots: 6
apertures:
  - {at: [0, 0, 1], axis: x}
obstacles:
  - {box: {min: [8, 0, 0], max: [10, 4, 4]}}
goal:
  reach: [11, 4, 0]
