"""The ``inchworm`` command line."""
