# inchworm sweep figure6: GS=45, 100 robots, reach-floor goal, seed 1, instance 2
grid: 45
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [42, 31, 0]}
