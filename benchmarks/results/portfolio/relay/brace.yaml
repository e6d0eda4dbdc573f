name: brace
description: A rider with another robot right behind it steps forward and down, bracing on it.
employable: [x, y]
displacement: "+4u -1w"
axis: "+u"
supported: "0..3u -1w"
occupied: "-1u"
free: "4..7u"
becomes: structure
