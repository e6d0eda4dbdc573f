"""The ``stride`` pack: this package's directory holds its YAML specs (``inchworm --actions paper stride``)."""
