"""The whole device in 3-D: the device URDF on a free-flyer, its feet held by 6-D contacts."""
