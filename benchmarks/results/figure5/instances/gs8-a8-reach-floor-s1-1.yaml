# inchworm sweep figure5: GS=8, 8 robots, reach-floor goal, seed 1, instance 1
grid: 8
robots: 8
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [5, 3, 0]}
