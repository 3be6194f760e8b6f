"""Track geometry: a closed rounded-rectangle loop and an open straight road, as highway-env Roads.

Both expose the same arc-length parametrisation of their centreline,
``s ↦ (x, y, heading, curvature)``, the inverse projection ``(x, y) ↦ (s, lateral offset)``, and
the forward arc-length gap between two positions along the track (wrapping on the loop).

World frame: x to the right, y up, heading counter-clockwise from +x; the loop is driven
counter-clockwise (left turns, curvature +1/R in the corners). highway-env's ``CircularLane`` with
``clockwise=True`` increases its phase with distance, which is counter-clockwise in this frame.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from highway_env.road.lane import AbstractLane, CircularLane, LineType, StraightLane
from highway_env.road.road import LaneIndex, Road, RoadNetwork

from agents.vehicle import FloatArray, VehicleConfigError, require_positive

TWO_PI = 2.0 * math.pi


def wrap_angle_rad(angle_rad: float) -> float:
    """Wrap an angle into (−π, π] (rad)."""
    return angle_rad - TWO_PI * math.ceil((angle_rad - math.pi) / TWO_PI)


def wrap_angles_rad(angle_rad: FloatArray) -> FloatArray:
    """Vectorised :func:`wrap_angle_rad`: any shape, same shape out (rad)."""
    return np.asarray(angle_rad - TWO_PI * np.ceil((angle_rad - np.pi) / TWO_PI), dtype=np.float64)


class Pose(NamedTuple):
    """A point of the centreline: position (m), heading (rad, in (−π, π]), curvature (1/m)."""

    x_m: float
    y_m: float
    heading_rad: float
    curvature_per_m: float


class _Segment(NamedTuple):
    """One centreline piece: a straight (radius 0) or a counter-clockwise arc."""

    start_m: float
    length_m: float
    x0_m: float
    y0_m: float
    heading0_rad: float
    radius_m: float  # 0 for a straight
    cx_m: float  # arc centre (unused for a straight)
    cy_m: float
    phase0_rad: float  # polar angle of the arc's start point about its centre


class Track:
    """Centreline of straight and counter-clockwise circular segments, plus its highway-env Road.

    Use :class:`LoopTrack` or :class:`StraightRoad`; this base holds the parametrisation.

    Attributes
    ----------
    road : highway_env.road.road.Road
        The Road (one lane per segment, nodes chained in driving order) the vehicles are put on.
    lane_indices : tuple of LaneIndex
        highway-env lane index of each segment, in driving order.
    length_m : float
        Centreline length (m): the lap length of a loop, the nominal length of a straight road.
    closed : bool
        True for a loop: arc positions wrap modulo ``length_m``.
    """

    def __init__(self, segments: list[_Segment], lanes: list[AbstractLane], closed: bool) -> None:
        self._segments = tuple(segments)
        self._starts_m = np.array([seg.start_m for seg in segments])
        self.length_m = float(segments[-1].start_m + segments[-1].length_m)
        self.closed = closed
        network = RoadNetwork()
        names = [f"n{i}" for i in range(len(lanes) + 1)]
        if closed:
            names[-1] = names[0]
        indices: list[LaneIndex] = []
        for i, lane in enumerate(lanes):
            network.add_lane(names[i], names[i + 1], lane)
            indices.append((names[i], names[i + 1], 0))
        self.lane_indices = tuple(indices)
        # highway-env only draws from np_random on paths we never take (random routes); a fixed
        # seed keeps nothing unseeded.
        self.road = Road(
            network=network,
            np_random=np.random.Generator(np.random.PCG64(0)),
            record_history=False,
            neighbour_vehicles_connected_lanes=True,
        )

    @property
    def n_segments(self) -> int:
        """Number of centreline segments."""
        return len(self._segments)

    def segment_start_m(self, segment: int) -> float:
        """Arc position (m) where segment ``segment`` starts."""
        return self._segments[segment].start_m

    def segment_of(self, arc_m: float) -> int:
        """Index of the segment containing arc position ``arc_m`` (m; wrapped on a loop)."""
        s = self.normalise_arc(arc_m)
        index = int(np.searchsorted(self._starts_m, s, side="right")) - 1
        return min(max(index, 0), len(self._segments) - 1)

    def normalise_arc(self, arc_m: float) -> float:
        """Wrap ``arc_m`` into [0, length_m) on a loop; unchanged on an open road (m)."""
        if self.closed:
            s = arc_m % self.length_m
            return 0.0 if s >= self.length_m else s
        return arc_m

    def pose_at(self, arc_m: float) -> Pose:
        """Centreline pose at arc position ``arc_m`` (m).

        On a loop ``arc_m`` wraps; on an open road positions before 0 or past the end
        extrapolate along the first/last segment.
        """
        segment = self.segment_of(arc_m)
        return self._pose_on_segment(
            segment, self.normalise_arc(arc_m) - self._segments[segment].start_m
        )

    def _pose_on_segment(self, segment: int, along_m: float) -> Pose:
        seg = self._segments[segment]
        if seg.radius_m == 0.0:
            c, sn = math.cos(seg.heading0_rad), math.sin(seg.heading0_rad)
            return Pose(
                seg.x0_m + along_m * c,
                seg.y0_m + along_m * sn,
                wrap_angle_rad(seg.heading0_rad),
                0.0,
            )
        phi = seg.phase0_rad + along_m / seg.radius_m
        return Pose(
            seg.cx_m + seg.radius_m * math.cos(phi),
            seg.cy_m + seg.radius_m * math.sin(phi),
            wrap_angle_rad(phi + math.pi / 2),
            1.0 / seg.radius_m,
        )

    def poses_at(self, arc_m: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Vectorised :meth:`pose_at`.

        Parameters
        ----------
        arc_m : ndarray of float, shape (n,)
            Arc positions (m).

        Returns
        -------
        x_m, y_m, heading_rad, curvature_per_m : ndarray of float, shape (n,)
        """
        s = np.asarray(arc_m, dtype=np.float64)
        if self.closed:
            s = np.mod(s, self.length_m)
        index = np.clip(
            np.searchsorted(self._starts_m, s, side="right") - 1, 0, len(self._segments) - 1
        )
        table = np.array([seg[1:] for seg in self._segments])  # drop start_m
        starts = self._starts_m[index]
        _, x0, y0, h0, radius, cx, cy, p0 = table[index].T
        u = s - starts
        straight = radius == 0.0
        safe_r = np.where(straight, 1.0, radius)
        phi = p0 + u / safe_r
        x = np.where(straight, x0 + u * np.cos(h0), cx + radius * np.cos(phi))
        y = np.where(straight, y0 + u * np.sin(h0), cy + radius * np.sin(phi))
        heading = wrap_angles_rad(np.where(straight, h0, phi + np.pi / 2))
        curvature = np.where(straight, 0.0, 1.0 / safe_r)
        return x, y, heading, curvature

    def project_on_segment(self, segment: int, x_m: float, y_m: float) -> tuple[float, float]:
        """Local coordinates of a point relative to one segment.

        Returns
        -------
        along_m : float
            Distance along the segment from its start (m); may be < 0 or > its length.
        lateral_m : float
            Signed offset from the centreline (m), positive to the left of the driving direction.
        """
        seg = self._segments[segment]
        if seg.radius_m == 0.0:
            dx, dy = x_m - seg.x0_m, y_m - seg.y0_m
            c, sn = math.cos(seg.heading0_rad), math.sin(seg.heading0_rad)
            return dx * c + dy * sn, -dx * sn + dy * c
        dx, dy = x_m - seg.cx_m, y_m - seg.cy_m
        dphi = wrap_angle_rad(math.atan2(dy, dx) - seg.phase0_rad)
        # An arc shorter than a full turn: angles just before its start map to small negatives.
        if dphi < 0.0 and dphi * seg.radius_m < -(TWO_PI * seg.radius_m - seg.length_m) / 2:
            dphi += TWO_PI
        return dphi * seg.radius_m, seg.radius_m - math.hypot(dx, dy)

    def track_point(self, x_m: float, y_m: float, segment_hint: int) -> tuple[float, float, int]:
        """Project a point near the centreline, starting from the segment it was last on.

        Walks forward or backward from ``segment_hint`` while the point lies past a segment's
        end or before its start, so one call costs one or two segment projections.

        Returns
        -------
        arc_m : float
            Arc position of the projection (m; in [0, length_m) on a loop).
        lateral_m : float
            Signed lateral offset (m, positive to the left).
        segment : int
            Segment the point is on (the next hint).
        """
        n = len(self._segments)
        segment = segment_hint
        for _ in range(n):
            along, lateral = self.project_on_segment(segment, x_m, y_m)
            seg_len = self._segments[segment].length_m
            if along > seg_len and (self.closed or segment < n - 1):
                segment = (segment + 1) % n
                continue
            if along < 0.0 and (self.closed or segment > 0):
                previous = (segment - 1) % n
                prev_along, _ = self.project_on_segment(previous, x_m, y_m)
                if prev_along <= self._segments[previous].length_m:
                    segment = previous
                    continue
            break
        arc = self.normalise_arc(self._segments[segment].start_m + along)
        return arc, lateral, segment

    def project(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Arc position and lateral offset (m) of the closest centreline point (global search).

        Slower than :meth:`track_point` (visits every segment); for one-off queries.
        """
        n = len(self._segments)
        best_dist, best_arc, best_lateral = math.inf, 0.0, 0.0
        for i, seg in enumerate(self._segments):
            along, lateral = self.project_on_segment(i, x_m, y_m)
            low = -math.inf if (not self.closed and i == 0) else 0.0
            high = math.inf if (not self.closed and i == n - 1) else seg.length_m
            clipped = min(max(along, low), high)
            pose = self._pose_on_segment(i, clipped)
            dist = math.hypot(x_m - pose.x_m, y_m - pose.y_m)
            if dist < best_dist:
                best_dist, best_arc, best_lateral = dist, seg.start_m + clipped, lateral
        return self.normalise_arc(best_arc), best_lateral

    def gap_m(self, rear_arc_m: float, front_arc_m: float) -> float:
        """Arc length (m) from ``rear_arc_m`` forward to ``front_arc_m``.

        On a loop the result is in [0, length_m) (going forward across the wrap point); on an
        open road it is the plain difference (negative if "front" is behind).
        """
        if self.closed:
            return (front_arc_m - rear_arc_m) % self.length_m
        return front_arc_m - rear_arc_m

    def lane_local(self, arc_m: float) -> tuple[LaneIndex, float]:
        """highway-env lane index and longitudinal lane coordinate (m) of arc position ``arc_m``."""
        segment = self.segment_of(arc_m)
        return self.lane_indices[segment], self.normalise_arc(arc_m) - self._segments[
            segment
        ].start_m


def _lane_kwargs(lane_width_m: float, speed_limit_mps: float) -> dict[str, object]:
    return {
        "width": lane_width_m,
        "line_types": (LineType.CONTINUOUS, LineType.CONTINUOUS),
        "speed_limit": speed_limit_mps,
    }


class LoopTrack(Track):
    """Closed rounded rectangle driven counter-clockwise (the paper's 38 m × 33 m perimeter).

    Parameters
    ----------
    width_m, height_m : float
        Outer extent of the driven centreline along x and y (m). Defaults: 38 × 33 m.
    corner_radius_m : float
        Radius of the four quarter-circle corners (m). The lap is
        ``2·(width + height) − (8 − 2π)·R``; the default 3.5 m gives 135.99 m, i.e. 80 s and 800
        samples at 10 Hz at 1.7 m/s.
    lane_width_m : float
        Lane width (m), for highway-env's ``on_lane`` tests and rendering.
    speed_limit_mps : float
        Lane speed limit given to highway-env (m/s); campus-sized instead of its 20 m/s.

    The lower-left corner of the extent is the origin; arc position 0 is the start of the
    bottom straight, at (R, 0), heading +x.
    """

    def __init__(
        self,
        width_m: float = 38.0,
        height_m: float = 33.0,
        corner_radius_m: float = 3.5,
        lane_width_m: float = 3.0,
        speed_limit_mps: float = 6.0,
    ) -> None:
        problems: list[tuple[str, str]] = []
        for key, value in (
            ("width_m", width_m),
            ("height_m", height_m),
            ("corner_radius_m", corner_radius_m),
            ("lane_width_m", lane_width_m),
            ("speed_limit_mps", speed_limit_mps),
        ):
            require_positive(problems, key, value)
        if not problems and 2.0 * corner_radius_m >= min(width_m, height_m):
            problems.append(
                (
                    "corner_radius_m",
                    "expected < min(width_m, height_m)/2 so every "
                    f"straight is non-empty, got {corner_radius_m}",
                )
            )
        if problems:
            raise VehicleConfigError(problems)
        self.width_m = width_m
        self.height_m = height_m
        self.corner_radius_m = corner_radius_m
        r, w, h = corner_radius_m, width_m, height_m
        kw = _lane_kwargs(lane_width_m, speed_limit_mps)
        # (straight start, heading, straight length, corner centre) for bottom, right, top, left.
        sides = (
            ((r, 0.0), 0.0, w - 2 * r, (w - r, r)),
            ((w, r), math.pi / 2, h - 2 * r, (w - r, h - r)),
            ((w - r, h), math.pi, w - 2 * r, (r, h - r)),
            ((0.0, h - r), -math.pi / 2, h - 2 * r, (r, r)),
        )
        segments: list[_Segment] = []
        lanes: list[AbstractLane] = []
        s = 0.0
        for (x0, y0), heading, length, (cx, cy) in sides:
            c, sn = math.cos(heading), math.sin(heading)
            end = (x0 + length * c, y0 + length * sn)
            segments.append(_Segment(s, length, x0, y0, heading, 0.0, 0.0, 0.0, 0.0))
            lanes.append(StraightLane((x0, y0), end, **kw))
            s += length
            phase0 = heading - math.pi / 2
            arc_len = r * math.pi / 2
            segments.append(_Segment(s, arc_len, end[0], end[1], heading, r, cx, cy, phase0))
            lanes.append(
                CircularLane((cx, cy), r, phase0, phase0 + math.pi / 2, clockwise=True, **kw)
            )
            s += arc_len
        super().__init__(segments, lanes, closed=True)

    @staticmethod
    def lap_length_for(width_m: float, height_m: float, corner_radius_m: float) -> float:
        """Closed-form lap length (m) of a rounded rectangle with this extent and corner radius."""
        return 2.0 * (width_m + height_m) - (8.0 - TWO_PI) * corner_radius_m

    @staticmethod
    def corner_radius_for(width_m: float, height_m: float, lap_length_m: float) -> float:
        """Corner radius (m) giving a lap of ``lap_length_m`` within a width × height extent."""
        return (2.0 * (width_m + height_m) - lap_length_m) / (8.0 - TWO_PI)


class StraightRoad(Track):
    """One long straight lane along +x from the origin, for link-budget studies beyond 100 m.

    Parameters
    ----------
    length_m : float
        Nominal lane length (m). Arc positions past either end extrapolate along the lane.
    lane_width_m, speed_limit_mps : float
        As for :class:`LoopTrack`.
    """

    def __init__(
        self, length_m: float = 2000.0, lane_width_m: float = 3.0, speed_limit_mps: float = 6.0
    ) -> None:
        problems: list[tuple[str, str]] = []
        for key, value in (
            ("length_m", length_m),
            ("lane_width_m", lane_width_m),
            ("speed_limit_mps", speed_limit_mps),
        ):
            require_positive(problems, key, value)
        if problems:
            raise VehicleConfigError(problems)
        segment = _Segment(0.0, length_m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        lane = StraightLane(
            (0.0, 0.0), (length_m, 0.0), **_lane_kwargs(lane_width_m, speed_limit_mps)
        )
        super().__init__([segment], [lane], closed=False)
