# inchworm sweep figure6: GS=20, 100 robots, reach-floor goal, seed 1, instance 1
grid: 20
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [10, 0, 0]}
