# inchworm sweep figure6: GS=30, 100 robots, reach-floor goal, seed 1, instance 0
grid: 30
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [28, 17, 0]}
