"""What is on the air, where: power sums, receiver locks, peak interference, capture, busy state.

Pure array state of ``N`` stations, no SimPy: the medium (:mod:`cosim.net.medium`) calls
:meth:`OnAirState.begin` when a frame starts and :meth:`OnAirState.finish` when it ends, with
the current time, and turns what they return into MAC callbacks and reception decisions.

Rules (IEEE 802.11-2016 §17.3.10.6 for the OFDM PHY's CCA, 10 MHz):

- a receiver *detects* a frame whose received power is ≥ ``cca_threshold_dbm`` (the preamble
  and SIGNAL field are sent at the base rate, so whatever the data rate); if it is neither
  transmitting nor locked on another frame it *locks* on it for the frame's duration;
- carrier sense is busy while the station transmits, is locked, or the total power of the
  frames present is ≥ ``ed_threshold_dbm`` (energy detection, for missed preambles);
- frame capture (optional): a locked receiver re-locks on a new frame at least
  ``frame_capture_db`` stronger; the first frame is then lost there (``COL``).

Each station's busy edge (when carrier sense last turned busy, and the collision window of the
frame that made it so) and idle edge are kept, so the MAC can tell whether it has *seen* a busy
edge yet (:mod:`cosim.net.station`), and the carrier-sense busy time is integrated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from channel.protocols import LossCause

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]
CauseArray = NDArray[np.int8]

HALF_DUPLEX = np.int8(LossCause.HALF_DUPLEX)
RXB = np.int8(LossCause.RXB)
COL = np.int8(LossCause.COL)
PRO = np.int8(LossCause.PRO)
SEN = np.int8(LossCause.SEN)
_NONE: IntArray = np.zeros(0, dtype=np.intp)


@dataclass(slots=True, eq=False)
class AirFrame:
    """One frame while it is on the air, arrays over its receivers (shape (n,) each).

    Attributes
    ----------
    frame_id, sender : int
    receivers : ndarray of intp
        Sorted station indices (the sender excluded).
    rx_power_dbm, rx_power_mw : ndarray of float
        Received power, fading included (dBm, mW).
    status : ndarray of int8
        0, or a cause known before the end: ``HALF_DUPLEX``, ``RXB`` or ``COL`` (captured away).
    peak_interference_mw : ndarray of float
        Peak summed power of the other frames present while this one was on the air (mW).
    touched : bool
        Whether ``status`` holds any non-zero entry.
    detected : ndarray of bool
        Received power ≥ the detection threshold.
    start_s : float
        When it went on the air (s).
    turned_busy : ndarray of intp
        Stations whose carrier sense it turned busy at its start (sender excluded).
    alone : bool
        Nothing else was on the air at its start and nothing else began during it.
    """

    frame_id: int
    sender: int
    receivers: IntArray
    rx_power_dbm: FloatArray
    rx_power_mw: FloatArray
    status: CauseArray
    peak_interference_mw: FloatArray
    touched: bool
    detected: NDArray[np.bool_]
    start_s: float
    turned_busy: IntArray
    alone: bool


class OnAirState:
    """Power present, locks and carrier sense of ``n`` stations.

    Parameters
    ----------
    n : int
        Number of stations.
    cca_threshold_dbm : float
        Preamble detection (and locking) threshold (dBm).
    ed_threshold_dbm : float
        Energy-detection threshold on the total power present (dBm).
    frame_capture_db : float or None
        Re-lock margin (dB); ``None``: a locked receiver never switches.
    """

    def __init__(
        self,
        n: int,
        cca_threshold_dbm: float,
        ed_threshold_dbm: float,
        frame_capture_db: float | None = None,
    ) -> None:
        self.n = n
        self.cca_threshold_dbm = float(cca_threshold_dbm)
        self.ed_mw = 10.0 ** (float(ed_threshold_dbm) / 10.0)
        self.frame_capture_db = frame_capture_db
        self._ed_implies_detect = ed_threshold_dbm >= cca_threshold_dbm
        self.power_mw = np.zeros(n)
        """Total power of the frames on air at each station (mW), own transmission excluded."""
        self.n_on_air = np.zeros(n, dtype=np.int32)
        self.locked = np.full(n, -1, dtype=np.int64)
        """Frame id each station is locked on, −1 if none."""
        self.transmitting = np.zeros(n, dtype=bool)
        self.busy = np.zeros(n, dtype=bool)
        """Carrier sense: transmitting, locked, or power present ≥ ED."""
        self.busy_edge_s = np.zeros(n)
        """When carrier sense last turned busy (s)."""
        self.busy_window_s = np.zeros(n)
        """Collision window of the frame that made it busy then (s); 0 for an own transmission."""
        self.idle_since_s = np.full(n, -np.inf)
        """When carrier sense last turned idle (s); −inf: never busy."""
        self.busy_time_s = np.zeros(n)
        """Carrier-sense busy time integrated up to the last idle edge (s)."""
        self.frames: dict[int, AirFrame] = {}

    # --- start ---------------------------------------------------------------------------------

    def begin(
        self,
        frame_id: int,
        sender: int,
        receivers: IntArray,
        rx_power_dbm: FloatArray,
        rx_power_mw: FloatArray,
        window_s: FloatArray,
        now_s: float,
    ) -> IntArray:
        """Put a frame on the air now; return the stations whose carrier sense turned busy.

        ``window_s`` (shape (n,)) is each receiver's collision window for this frame; it is
        stored with the busy edge of the stations this frame makes busy. The sender is not in
        the returned array (its own MAC started the transmission).
        """
        s = sender
        if self.transmitting[s]:
            raise ValueError(f"station {s} started a transmission while transmitting")
        alone = not self.frames
        if alone:
            turned, detected = self._begin_on_empty(receivers, rx_power_dbm, rx_power_mw, frame_id)
            status = np.zeros(receivers.shape[0], dtype=np.int8)
            interference = np.zeros(receivers.shape[0])
            touched = False
        else:
            turned, detected, status, interference = self._begin_general(
                frame_id, s, receivers, rx_power_dbm, rx_power_mw
            )
            touched = bool(np.count_nonzero(status))
        if not self.busy[s]:
            self.busy_edge_s[s] = now_s
            self.busy_window_s[s] = 0.0
        self.transmitting[s] = True
        self.busy[s] = True
        who = receivers[turned]
        if who.shape[0]:
            self.busy_edge_s[who] = now_s
            self.busy_window_s[who] = window_s[turned]
        self.frames[frame_id] = AirFrame(
            frame_id,
            s,
            receivers,
            rx_power_dbm,
            rx_power_mw,
            status,
            interference,
            touched,
            detected,
            now_s,
            who,
            alone,
        )
        return who

    def _begin_on_empty(
        self, cand: IntArray, rx_dbm: FloatArray, rx_mw: FloatArray, frame_id: int
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """Nothing else on the air: nobody transmits, is locked or has power present."""
        self.power_mw[cand] = rx_mw
        self.n_on_air[cand] = 1
        detect = rx_dbm >= self.cca_threshold_dbm
        self.locked[cand[detect]] = frame_id
        now_busy = detect if self._ed_implies_detect else (detect | (rx_mw >= self.ed_mw))
        self.busy[cand] = now_busy
        return now_busy, detect

    def _begin_general(
        self, fid: int, s: int, cand: IntArray, rx_dbm: FloatArray, rx_mw: FloatArray
    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_], CauseArray, FloatArray]:
        # The sender stops decoding whatever it was locked on (it transmits within the
        # collision window) and every frame on air that reaches it is lost there: HALF_DUPLEX
        # takes precedence over RXB and capture.
        self.locked[s] = -1
        for other in self.frames.values():
            r = other.receivers
            k = int(np.searchsorted(r, s))
            other.alone = False
            if k < r.shape[0] and r[k] == s:
                other.status[k] = HALF_DUPLEX
                other.touched = True
        busy = self.busy
        was_busy = busy[cand]
        power = self.power_mw[cand] + rx_mw
        self.power_mw[cand] = power
        count = self.n_on_air[cand] + 1
        self.n_on_air[cand] = count

        status = np.zeros(cand.shape[0], dtype=np.int8)
        tx_there = self.transmitting[cand]
        status[tx_there] = HALF_DUPLEX
        detected = rx_dbm >= self.cca_threshold_dbm
        detect = detected & ~tx_there
        locked = self.locked[cand]
        already = locked >= 0
        contested = detect & already
        status[contested] = RXB
        locks = detect & ~already
        locked[locks] = fid
        self.locked[cand[locks]] = fid
        if self.frame_capture_db is not None and np.count_nonzero(contested):
            self._capture(fid, cand, rx_dbm, contested, locked, status, self.frame_capture_db)

        interference = power - rx_mw
        interference[count == 1] = 0.0
        np.maximum(interference, 0.0, out=interference)
        for other in self.frames.values():
            present = self.power_mw[other.receivers] - other.rx_power_mw
            np.maximum(other.peak_interference_mw, present, out=other.peak_interference_mw)

        now_busy = tx_there | (locked >= 0) | (power >= self.ed_mw)
        busy[cand] = now_busy
        return now_busy & ~was_busy, detected, status, interference

    def _capture(
        self,
        fid: int,
        cand: IntArray,
        rx_dbm: FloatArray,
        contested: NDArray[np.bool_],
        locked: NDArray[np.int64],
        status: CauseArray,
        margin_db: float,
    ) -> None:
        """Re-lock receivers where the new frame is stronger by ``margin_db``."""
        for k in np.flatnonzero(contested).tolist():
            old = self.frames[int(locked[k])]
            r = int(cand[k])
            j = int(np.searchsorted(old.receivers, r))
            if rx_dbm[k] >= old.rx_power_dbm[j] + margin_db:
                if old.status[j] == 0:
                    old.status[j] = COL
                    old.touched = True
                status[k] = 0
                locked[k] = fid
                self.locked[r] = fid

    # --- end -----------------------------------------------------------------------------------

    def finish(self, frame_id: int, now_s: float) -> tuple[AirFrame, IntArray, bool]:
        """Take a frame off the air now.

        Returns the frame, the stations whose carrier sense turned idle (sender excluded) and
        whether the sender's did.
        """
        fr = self.frames.pop(frame_id)
        s = fr.sender
        cand = fr.receivers
        busy = self.busy
        self.transmitting[s] = False
        if fr.alone:
            # Alone on the air all along: exactly the stations it made busy turn idle, all
            # busy since its start.
            self.power_mw[cand] = 0.0
            self.n_on_air[cand] = 0
            self.locked[cand] = -1
            idle = fr.turned_busy
            busy[idle] = False
            self.busy_time_s[idle] += now_s - fr.start_s
            self.idle_since_s[idle] = now_s
            sender_idle = True
        else:
            if not self.frames:
                self.power_mw[cand] = 0.0
                self.n_on_air[cand] = 0
                self.locked[cand] = -1
                idle = cand[busy[cand]]
                busy[cand] = False
                sender_idle = True
            else:
                was_busy = busy[cand]
                power = self.power_mw[cand] - fr.rx_power_mw
                count = self.n_on_air[cand] - 1
                power[count == 0] = 0.0
                self.power_mw[cand] = power
                self.n_on_air[cand] = count
                locked = self.locked[cand]
                mine = locked == frame_id
                locked[mine] = -1
                self.locked[cand[mine]] = -1
                now_busy = self.transmitting[cand] | (locked >= 0) | (power >= self.ed_mw)
                busy[cand] = now_busy
                idle = cand[was_busy & ~now_busy]
                sender_idle = not (self.locked[s] >= 0 or self.power_mw[s] >= self.ed_mw)
            if idle.shape[0]:
                self.busy_time_s[idle] += now_s - self.busy_edge_s[idle]
                self.idle_since_s[idle] = now_s
        if sender_idle:
            busy[s] = False
            self.busy_time_s[s] += now_s - self.busy_edge_s[s]
            self.idle_since_s[s] = now_s
        return fr, idle, sender_idle

    def busy_time_until(self, now_s: float) -> FloatArray:
        """Carrier-sense busy time of every station from the start to ``now_s`` (s), shape (n,)."""
        total = self.busy_time_s.copy()
        total[self.busy] += now_s - self.busy_edge_s[self.busy]
        return total


def combine_causes(
    model_cause: CauseArray,
    status: CauseArray,
    touched: bool,
    detected: NDArray[np.bool_],
    all_detected: bool = False,
) -> CauseArray:
    """Final cause per receiver, by :data:`channel.protocols.LOSS_PRECEDENCE`.

    Parameters
    ----------
    model_cause : ndarray of int8, shape (n,)
        The reception model's cause (``NONE``, ``PRO`` or ``COL``).
    status : ndarray of int8, shape (n,)
        The medium's causes found while on air (``HALF_DUPLEX``, ``RXB``, ``COL``), else 0.
    touched : bool
        Whether ``status`` has any non-zero entry (skips its work when not).
    detected : ndarray of bool, shape (n,)
        Received power ≥ the preamble-detection threshold; elsewhere the cause is ``SEN``.
    all_detected : bool
        The caller knows every entry of ``detected`` is true (skips its work).

    Returns
    -------
    ndarray of int8, shape (n,)
        SEN, else HALF_DUPLEX, else RXB, else PRO, else COL, else NONE.
    """
    if not touched and all_detected:
        return np.asarray(model_cause, dtype=np.int8)
    cause = np.array(model_cause, dtype=np.int8)
    if touched:
        mac = (status == HALF_DUPLEX) | (status == RXB)
        cause[mac] = status[mac]
        captured = (status == COL) & (cause == 0)
        cause[captured] = COL
    if not all_detected:
        cause[~detected] = SEN
    return cause
