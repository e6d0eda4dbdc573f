name: hang
description: >
  A rider at the end of a line (a beam) crawls over the end, head first, and hangs under
  the line's last connector as a post pointing down; the robot becomes structure.
employable: [x, y]
displacement: "+3u -2w"     # connector 1 (the back end) ends at the top, under the beam
axis: "-w"                  # ... the head at the bottom
supported: "0..3u -1w"      # the line end it lies on
free: "4u -5..0w"           # swept: the column just past the end, down which it swings
becomes: structure
