# inchworm sweep figure5: GS=10, 5 robots, reach-floor goal, seed 1, instance 1
grid: 10
robots: 5
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [9, 9, 0]}
