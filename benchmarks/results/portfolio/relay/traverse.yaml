name: traverse
description: One connector forward along the structure it rides on (inchworm step).
employable: [x, y, z]
displacement: "+1u"
axis: "+u"
supported: "1..4u -1w"      # the structure under the mover's new cells
becomes: transit
