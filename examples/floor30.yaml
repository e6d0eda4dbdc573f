# A floor target across a 30^3 room: the structure runs 20 cells along x, then 20 along y.
# Nine robots are delivered one after another, so a schedule overlaps their journeys:
#   inchworm plan examples/floor30.yaml --planner assembly --schedule -o out
#   inchworm view examples/floor30.yaml --plan out/schedule.json
grid: 30
robots: 30
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  reach: [20, 20, 0]
