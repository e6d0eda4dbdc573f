# inchworm sweep figure5: GS=12, 12 robots, reach-floor goal, seed 1, instance 1
grid: 12
robots: 12
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [8, 0, 0]}
