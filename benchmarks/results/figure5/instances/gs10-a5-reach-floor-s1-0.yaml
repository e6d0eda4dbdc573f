# inchworm sweep figure5: GS=10, 5 robots, reach-floor goal, seed 1, instance 0
grid: 10
robots: 5
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [8, 7, 0]}
