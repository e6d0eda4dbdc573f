# The paper's setting: GS = 10 with 10 robots, one aperture, a target across the room.
grid: 10
robots: 10
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  reach: [7, 9, 0]
