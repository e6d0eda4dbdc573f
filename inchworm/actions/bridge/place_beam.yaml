name: place_beam
description: >
  A vertical rider beside the top of a post swings up over it and lies across the post's
  top, sideways (a right angle, as place_right_angle makes on the floor): a beam that
  starts the next layer; the robot becomes structure.
employable: [+z]
displacement: "+4u -3v -1w"   # connector 1 (the foot) swings over to the beam's far end
axis: "+v"                    # ... and the head ends on top of the post
supported: "0..3u -1w"        # the post
free: "4u -3..0v"             # swept: beside the beam's place, on the rider's side
becomes: structure
