"""The gym's action and observation layouts, and the reward weights (all documented here).

Actions
-------
Content of the agent's next frame(s), index into :data:`CONTENTS`:

===  ================  ====================================================================
0    ``skip``          no frame this beacon interval
1    ``abnormality``   only the own θ and word (``awareness.share = "abnormality"``), 70 B
2    ``observations``  the sensor sample (the paper's case), 74 B
===  ================  ====================================================================

With ``tx_powers_dbm`` and/or ``rates_mbps`` the action is ``MultiDiscrete([3, P, R])``:
content, index into the powers, index into the rates (a length-1 set where not given).

Observation (``float32``, finite bounds), for ``K = max_neighbours`` slots:

=====================  ==========================================  ======================
index                  what                                        bounds
=====================  ==========================================  ======================
0                      own θ (own filter of itself)                [0, 1]
1                      the station's CBR, last 100 ms              [0, 1]
2                      MAC queue length (frames)                   [0, radio.queue_limit]
3 + 5s + 0             slot s in use (1) or empty (0)              [0, 1]
3 + 5s + 1             last θ of neighbour s (own view of it)      [0, 1]
3 + 5s + 2             age of information of neighbour s (s)       [0, age_cap_s]
3 + 5s + 3             windowed packet-loss ratio from s           [0, 1]
3 + 5s + 4             distance to s's last reported position (m)  [0, distance_cap_m]
=====================  ==========================================  ======================

Neighbours are the other awareness members in station order. A neighbour never heard has θ 0,
age and distance at their caps and loss ratio 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from channel.rates import RATES_MBPS
from cosim.awareness.bank import ShareKind

CONTENTS: tuple[ShareKind, ...] = ("skip", "abnormality", "observations")
"""Action index → frame content."""
SKIP, ABNORMALITY, OBSERVATIONS = range(3)

OWN_FEATURES = 3
NEIGHBOUR_FEATURES = 5

RATE_SET_MBPS: tuple[float, ...] = tuple(RATES_MBPS)
"""The eight 802.11p rates at 10 MHz (IEEE 802.11-2016 clause 17): 3 … 27 Mbps."""
POWER_SET_DBM: tuple[float, ...] = (0.0, 10.0, 20.0, 23.0, 33.0)
"""Transmit powers: 0/10/20 dBm (the 802.11 OCB classes A/B/C output powers), 23 dBm (ETSI EN
302 571 limit for the service channels) and 33 dBm (its EIRP limit on the control channel)."""


class GymConfigError(ValueError):
    """A constructor argument of a gym environment is invalid (the message names it)."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of ``r = −(w_θ·e_θ + w_pos·e_pos + (w_air + w_cbr·excess)·airtime)``.

    Per step, for the deciding vehicle *e* and its observers *o* (the other members):

    - ``e_θ`` = mean over *o* of ``|θ_o(e) − θ_e(e)|``: how far the observers' view of *e*'s
      abnormality is from *e*'s own (θ ∈ [0, 1]);
    - ``e_pos`` = mean over *o* of the distance from *e*'s last position known to *o* to *e*'s
      true position (m), capped at ``position_cap_m`` (also when *o* never learned it);
    - ``airtime`` = *e*'s time on the air during the step (ms);
    - ``excess`` = ``max(0, CBR_e − cbr_target)``, *e*'s channel busy ratio over the last 100 ms.

    The CBR penalty is a surcharge on the vehicle's own airtime, not a constant: one vehicle's
    frames move the CBR by a fraction of a percent (a 74 B frame at 18 Mbps is 0.08 % of a
    100 ms window), so a penalty on the CBR itself would be a cost the agent cannot change and
    would teach it nothing. ETSI's decentralised congestion control (TS 102 687) acts the same
    way: above CBR limits it restricts each station's own time on the air.

    Attributes
    ----------
    theta : float
        Per unit of θ error. 1: an error of 0.4 (the default detection threshold) costs 0.4.
    position_m : float
        Per metre of position error. 0.1: the 6 m gap of the platoon costs 0.6, the same as a
        θ error beyond the detection threshold — an observer that does not know where the
        vehicle is has lost it as surely as one that misses its abnormality. The error grows by
        0.17 m per missing beacon at the track's 1.7 m/s, so one skipped beacon costs ≈ 0.017.
    airtime_ms : float
        Per millisecond on the air below the CBR target. 0.1: a 74 B frame at 18 Mbps (80 µs)
        costs 0.008, half of what one missing beacon costs in position error — on a free
        channel, sending every beacon pays.
    cbr : float
        Surcharge per millisecond on the air and per unit of CBR above the target. 100: at
        0.1 above the target a millisecond costs 10.1 instead of 0.1, a 74 B frame 0.81 — as
        much as a θ error twice the detection threshold: on a congested channel a beacon must
        buy awareness that would otherwise be lost. Reactive DCC in its restrictive state
        (CBR ≥ 0.62) cuts a station to about one frame per second; at the loaded scenario's
        CBR (≈ 0.66) this price makes half the beacon rate pay off against every beacon.
    cbr_target : float
        0.6: the ETSI TS 102 687 reactive DCC's restrictive state starts near 0.6 (CBR ≥ 0.62).
    position_cap_m : float
        10 m: beyond about twice the platoon gap an observer has lost the vehicle whatever the
        error; without a cap an observer that never heard a position (abnormality-only frames
        carry none) would dominate every other term.
    """

    theta: float = 1.0
    position_m: float = 0.1
    airtime_ms: float = 0.1
    cbr: float = 100.0
    cbr_target: float = 0.6
    position_cap_m: float = 10.0

    def __post_init__(self) -> None:
        problems = []
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                problems.append(
                    f"reward_weights.{f.name}: expected a finite number ≥ 0, got {value!r}"
                )
        if not problems and self.cbr_target > 1.0:
            problems.append(f"reward_weights.cbr_target: expected ≤ 1, got {self.cbr_target!r}")
        if problems:
            raise GymConfigError("; ".join(problems))
