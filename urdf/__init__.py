"""Packaged URDF data of stewart-pin (installed as ``stewart_pin.urdf``).

``stewart_platform.urdf`` is written by :func:`stewart_pin.write_urdf` from the
default :class:`stewart_pin.StewartGeometry`; a test fails if the two drift apart.
"""
