# inchworm sweep figure6: GS=35, 100 robots, reach-floor goal, seed 1, instance 3
grid: 35
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [23, 30, 0]}
