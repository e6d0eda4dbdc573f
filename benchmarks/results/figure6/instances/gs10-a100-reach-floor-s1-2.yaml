# inchworm sweep figure6: GS=10, 100 robots, reach-floor goal, seed 1, instance 2
grid: 10
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [6, 7, 0]}
