"""The whole device in 3-D: the planar laws on the free-flying device (``simulator``)."""
