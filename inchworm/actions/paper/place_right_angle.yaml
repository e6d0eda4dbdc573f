name: place_right_angle
description: >
  A rider at the end of a line places itself across the line's end, forming a right
  angle (an L corner) in the horizontal plane; the robot becomes structure.
employable: [x, y]
displacement: "+4u -3v -1w"
axis: "+v"
supported: "0..3u -1w"
free: "4u -3..0v"           # swept: above the arm it lowers into
becomes: structure
