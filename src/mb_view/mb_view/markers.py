"""The rotor as 3-D markers (``visualization_msgs/MarkerArray``): its body, the two bearing planes, the orbit trail.

Frame ``stator`` (inertial XYZ, Z up, origin at the nominal pivot point), as ``/rig/state``. The rotor moves by
micrometres and microradians: the displacements and tilts are drawn magnified by ``exaggeration``, the
dimensions at their true size.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

FRAME = 'stator'


@dataclass
class RotorGeometry:
    """What the markers draw, in metres (the defaults are those of the ``wang2005`` preset).

    Attributes
    ----------
    radius_m : float
        Radius of the rotor body (the 41 mm rotor yoke).
    upper_bearing_m, lower_bearing_m : float
        Axial distance from the centre of mass up to the upper and down to the lower bearing plane.
    laser_height_m : float
        Height of the laser target above the centre of mass.
    exaggeration : float
        Factor on the radial displacements and tilts.
    trail_points : int
        Laser samples in the orbit trail.
    """

    radius_m: float = 0.0205
    upper_bearing_m: float = 3.65e-3
    lower_bearing_m: float = 7.85e-3
    laser_height_m: float = 5e-3
    exaggeration: float = 1000.0
    trail_points: int = 400


def tilt_quaternion(tilt_x: float, tilt_y: float) -> tuple[float, float, float, float]:
    """The rotation of the rotor axis by the small angles about X and Y, as a rotation vector: (x, y, z, w)."""
    angle = math.hypot(tilt_x, tilt_y)
    if angle == 0.0:
        return 0.0, 0.0, 0.0, 1.0
    s = math.sin(angle / 2) / angle
    return tilt_x * s, tilt_y * s, 0.0, math.cos(angle / 2)


def _color(r: float, g: float, b: float, a: float) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


class RotorMarkers:
    """Builds the marker array from the latest rotor state and the laser samples seen so far.

    Parameters
    ----------
    geometry : RotorGeometry
        Dimensions and magnification.
    """

    def __init__(self, geometry: RotorGeometry):
        self.geometry = geometry
        self.trail: deque[tuple[float, float]] = deque(maxlen=max(2, geometry.trail_points))

    def add_laser(self, x_m: float, y_m: float) -> None:
        """Append a laser-target sample (radial X and Y [m]) to the orbit trail."""
        self.trail.append((x_m, y_m))

    def _marker(self, stamp, ns: str, kind: int) -> Marker:
        marker = Marker(ns=ns, id=0, type=kind, action=Marker.ADD)
        marker.header.stamp = stamp
        marker.header.frame_id = FRAME
        marker.pose.orientation.w = 1.0
        return marker

    def array(self, state) -> MarkerArray:
        """The markers for one ``mb_interfaces/RotorState``: rotor body, bearing planes, orbit trail.

        Parameters
        ----------
        state : mb_interfaces.msg.RotorState
            The rotor state (centre of mass, tilt); its stamp becomes the markers' stamp.

        Returns
        -------
        MarkerArray
            Namespaces ``rotor`` (a cylinder at the magnified centre-of-mass offset, tilted by the magnified
            tilt), ``upper_bearing`` and ``lower_bearing`` (thin discs at the bearing planes, on the stator
            axis) and ``orbit`` (a line strip of the magnified laser-target orbit at the laser height).
        """
        g = self.geometry
        k = g.exaggeration
        stamp = state.header.stamp
        z = state.position.z
        body = self._marker(stamp, 'rotor', Marker.CYLINDER)
        body.pose.position.x = k * state.position.x
        body.pose.position.y = k * state.position.y
        body.pose.position.z = z + (g.upper_bearing_m - g.lower_bearing_m) / 2
        (body.pose.orientation.x, body.pose.orientation.y, body.pose.orientation.z,
         body.pose.orientation.w) = tilt_quaternion(k * state.tilt_x, k * state.tilt_y)
        body.scale.x = body.scale.y = 2 * g.radius_m
        body.scale.z = g.upper_bearing_m + g.lower_bearing_m
        body.color = _color(0.6, 0.6, 0.65, 0.8)
        markers = [body]
        for ns, height in (('upper_bearing', g.upper_bearing_m), ('lower_bearing', -g.lower_bearing_m)):
            plane = self._marker(stamp, ns, Marker.CYLINDER)
            plane.pose.position.z = z + height
            plane.scale.x = plane.scale.y = 3 * g.radius_m
            plane.scale.z = 2e-4
            plane.color = _color(0.2, 0.5, 0.9, 0.35)
            markers.append(plane)
        orbit = self._marker(stamp, 'orbit', Marker.LINE_STRIP)
        orbit.scale.x = 2e-4
        orbit.color = _color(0.95, 0.4, 0.1, 1.0)
        orbit.points = [Point(x=k * x, y=k * y, z=z + g.laser_height_m) for x, y in self.trail]
        markers.append(orbit)
        return MarkerArray(markers=markers)
