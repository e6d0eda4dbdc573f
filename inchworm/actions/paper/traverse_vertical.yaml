name: traverse_vertical
description: >
  A rider on a line stands up in front of a post that rises from the line, to climb it.
employable: [x, y]
displacement: "+4u"
axis: "+w"
supported: "4u -1w, 5u 0..3w"   # the line under its foot and the post beside it
becomes: transit
