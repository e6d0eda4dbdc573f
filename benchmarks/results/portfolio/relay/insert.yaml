name: insert
description: >
  The deployer pushes a robot from outside onto the aperture's powered rail.
  The robot arrives in transit (it may move on); the rail under it is powered.
draws_robot: true
displacement: "0"
axis: "+u"
supported: "0..3u -1w"      # the rail under the aperture pose
becomes: transit
