# An 8x8x8 room with a pillar: the structure must go around it to reach (7, 6, 0).
grid: 8
robots: 8
apertures:
  - {at: [0, 1, 1], axis: x}
obstacles:
  - {box: {min: [5, 0, 0], max: [5, 4, 7]}}
goal:
  reach: [7, 6, 0]
