name: mount
description: >
  A vertical rider beside the top of a post climbs over the post's top onto the beam that
  lies across it (the one place_beam builds) and lies on top of the beam, along it.
employable: [+z]
displacement: "+5u -1w"                 # connector 1 ends above the post
axis: "-v"                              # ... the rider lies along the beam
supported: "0..3u -1w, 4u -3..0v -1w"   # the post it leaves and the beam under its new cells
free: "4..5u"                           # swept: the two cells above its head
becomes: transit
