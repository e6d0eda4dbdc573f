# A 6x6x6 room entered through one aperture on the west wall: reach a valve at (5, 4, 0).
grid: 6
robots: 6
apertures:
  - {at: [0, 1, 1], axis: x}     # robots enter lying on a powered rail at z = 0
goal:
  reach: [5, 4, 0]
