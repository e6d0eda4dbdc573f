# A cubic frame (the paper's Figure 8): twelve robots on the twelve edges of a box of
# 5 x 5 x 6 connectors, x 4..8, y 0..4, z 0..5. Each square is a pinwheel of four robots
# (each owns one corner), the four posts stand on the bottom corners and carry the top
# square. The goal names every robot's canonical pose ({at: lowest connector, axis}).
#   inchworm plan examples/cube.yaml --actions paper bridge --time-limit 120
grid: [9, 5, 7]
robots: 12
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  robots:
    # the bottom square, z = 0
    - {at: [4, 0, 0], axis: x}
    - {at: [8, 0, 0], axis: y}
    - {at: [5, 4, 0], axis: x}
    - {at: [4, 1, 0], axis: y}
    # the four posts, z = 1..4
    - {at: [4, 0, 1], axis: z}
    - {at: [8, 0, 1], axis: z}
    - {at: [8, 4, 1], axis: z}
    - {at: [4, 4, 1], axis: z}
    # the top square, z = 5
    - {at: [4, 0, 5], axis: x}
    - {at: [8, 0, 5], axis: y}
    - {at: [5, 4, 5], axis: x}
    - {at: [4, 1, 5], axis: y}
