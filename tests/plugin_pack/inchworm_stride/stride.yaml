actions:
  - name: stride
    description: Two connectors forward along the structure it rides on (a long inchworm step).
    employable: [x, y, z]
    displacement: "+2u"
    axis: "+u"
    supported: "2..5u -1w"      # the structure under the mover's new cells
    becomes: transit
