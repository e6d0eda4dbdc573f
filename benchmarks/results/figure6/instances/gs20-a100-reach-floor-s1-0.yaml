# inchworm sweep figure6: GS=20, 100 robots, reach-floor goal, seed 1, instance 0
grid: 20
robots: 100
apertures: [{at: [0, 0, 1], axis: x}]
goal: {reach: [17, 15, 0]}
