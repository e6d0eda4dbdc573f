name: traverse_horizontal
description: >
  A vertical rider at the foot of a post lies down onto the line, away from the post
  (the inverse of traverse_vertical).
employable: [+z]
displacement: "+1w"
axis: "+w"
supported: "-1u 0..4w, 0..3u -1w"   # the line under it and the post it leaves
becomes: transit
