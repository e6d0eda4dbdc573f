name: place_line
description: >
  A rider at the end of a line steps forward and down to extend the line by one robot;
  the robot becomes part of the structure.
employable: [x, y, z]
displacement: "+4u -1w"
axis: "+u"
supported: "0..3u -1w"      # the line end the rider lies on
free: "4..7u"               # swept: the rider reaches over before it lowers
becomes: structure
