"""Ground-truth abnormality labels: which vehicle is in the emergency manoeuvre, step by step.

Definition (``f`` = ``speed_fraction``, ``v_c`` = the world's cruise speed):

- **Leader**: abnormal from the instant it starts braking for a pedestrian (brake onset) until,
  having slowed below ``f·v_c``, its speed is back at or above ``f·v_c``. This covers braking,
  standing still while the pedestrian crosses, and re-accelerating.
- **Follower**: armed at the leader's brake onset; abnormal from the first instant its speed falls
  below ``f·v_c`` until it is back at or above ``f·v_c``. A follower that never drops below
  ``f·v_c`` is disarmed (it was never abnormal) as soon as the vehicle ahead of it is neither
  armed nor abnormal, so in a long platoon the stop wave is labelled all the way back.
"""

from __future__ import annotations

import enum


class _Phase(enum.Enum):
    IDLE = 0
    ARMED = 1
    ABNORMAL = 2


class ManoeuvreLabeler:
    """Label state machine of one vehicle (see the module docstring).

    Parameters
    ----------
    reference_speed_mps : float
        Cruise speed ``v_c`` (m/s).
    speed_fraction : float
        ``f`` in (0, 1]: "slowed" means below ``f·v_c``, "back at cruise" means at or above it.
    """

    def __init__(self, reference_speed_mps: float, speed_fraction: float) -> None:
        self._threshold_mps = speed_fraction * reference_speed_mps
        self._phase = _Phase.IDLE
        self._dipped = False

    @property
    def abnormal(self) -> bool:
        """Current label."""
        return self._phase is _Phase.ABNORMAL

    @property
    def idle(self) -> bool:
        """True when neither armed nor abnormal."""
        return self._phase is _Phase.IDLE

    def start_now(self) -> None:
        """Leader's brake onset: abnormal from this instant."""
        self._phase = _Phase.ABNORMAL
        self._dipped = False

    def arm(self) -> None:
        """Follower: the leader has started braking; abnormal once this vehicle slows down."""
        if self._phase is _Phase.IDLE:
            self._phase = _Phase.ARMED

    def disarm(self) -> None:
        """Follower: the vehicle ahead is back to normal; if never slowed, this one stays normal."""
        if self._phase is _Phase.ARMED:
            self._phase = _Phase.IDLE

    def update(self, speed_mps: float) -> bool:
        """Advance with the vehicle's current speed (m/s); returns the label for this instant."""
        slow = speed_mps < self._threshold_mps
        if self._phase is _Phase.ARMED and slow:
            self._phase = _Phase.ABNORMAL
            self._dipped = True
        elif self._phase is _Phase.ABNORMAL:
            if slow:
                self._dipped = True
            elif self._dipped:
                self._phase = _Phase.IDLE
                self._dipped = False
        return self._phase is _Phase.ABNORMAL
