# inchworm sweep figure5: GS=10, 10 robots, reach-floor goal, seed 1, instance 1
grid: 10
robots: 10
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [9, 2, 0]}
