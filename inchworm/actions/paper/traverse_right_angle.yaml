name: traverse_right_angle
description: >
  A rider at the end of a line turns the corner onto the arm of an L (the corner that
  place_right_angle builds) and lies on top of the arm.
employable: [x, y]
displacement: "+4u -3v"
axis: "+v"
supported: "4u -3..0v -1w"  # the arm
becomes: transit
