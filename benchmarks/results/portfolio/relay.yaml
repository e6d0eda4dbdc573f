grid: [16, 3, 3]
robots: 3
apertures: [{at: [0, 1, 1], axis: x}]
structure: [{at: [4, 1, 0], axis: x}]
goal:
  robots: [{at: [8, 1, 0], axis: x}]
