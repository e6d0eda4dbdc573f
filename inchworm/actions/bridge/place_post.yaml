name: place_post
description: >
  A rider at the end of a line stands up on the line's last connector, pivoting about its
  front end, and becomes a post: something the next riders can climb.
employable: [x, y]
displacement: "+3u +3w"     # connector 1 (the back end) swings up to the top
axis: "-w"                  # ... and the front end stays where it was: the post's foot
supported: "0..3u -1w"      # the line end the rider lies on
free: "1..2u 1..2w"         # swept: the quarter turn above the rider
becomes: structure
