# inchworm sweep figure6: GS=50, 100 robots, reach-floor goal, seed 1, instance 0
grid: 50
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [34, 23, 0]}
