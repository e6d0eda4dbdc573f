# inchworm sweep figure6: GS=15, 100 robots, reach-floor goal, seed 1, instance 0
grid: 15
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [8, 13, 0]}
