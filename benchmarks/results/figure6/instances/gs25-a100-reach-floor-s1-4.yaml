# inchworm sweep figure6: GS=25, 100 robots, reach-floor goal, seed 1, instance 4
grid: 25
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [12, 4, 0]}
