name: place_ceiling
description: >
  A vertical rider at the top of a post swings over it and lies across the post's top,
  starting the next layer; the robot becomes structure.
employable: [+z]
displacement: "+4u +1w"
axis: "-w"
supported: "0..3u -1w"          # the post
free: "5u -2..1w"               # swept: it passes over the beam's place
becomes: structure
