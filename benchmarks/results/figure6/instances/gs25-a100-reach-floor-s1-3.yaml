# inchworm sweep figure6: GS=25, 100 robots, reach-floor goal, seed 1, instance 3
grid: 25
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [14, 5, 0]}
