# A beam of three robots cantilevered end to end from the rail's last connector, and a
# goal that sends a robot out along its top. The root joint carries 44 N·m of the
# beam's own weight (88 % of a connector's 50 N·m with the default physics); the rider's
# weight on the way out breaks it. `inchworm validate --statics` names the step.
grid: [20, 3, 5]
robots: 1
apertures: [{at: [0, 0, 2], axis: x}]
structure:
  - {at: [4, 0, 1], axis: x}
  - {at: [8, 0, 1], axis: x}
  - {at: [12, 0, 1], axis: x}
goal: {reach: [14, 0, 3]}
