"""Collective awareness inside the SimPy run: every vehicle runs one MJPF per vehicle.

Vehicle *i* holds the models of all vehicles and runs, as SimPy processes, one filter per
vehicle *j*. Its own filter (*j = i*) consumes its own samples at the sampling instants; its
filter of another vehicle consumes exactly the frames that vehicle's radio delivered to *i*, at
their arrival times. A lost frame is never seen: the filter predicts through the gap when the
next frame arrives (:meth:`agents.mjpf.MJPF.step_at`). No filter reads another vehicle's ground
truth.

What frames carry (``awareness.share``):

- ``observations``: the sensor sample (the paper's evaluated case);
- ``abnormality``: only the sender's own θ and most likely word, which the receiver adopts as
  its view of the sender;
- ``adaptive``: observations while the sender's estimate of its worst link's loss ratio and its
  distance to the farthest neighbour are below thresholds, abnormality otherwise; in abnormality
  mode every ``adaptive_probe_every``-th frame still carries observations, so neighbours keep
  learning positions and the sender can switch back.

A caller may take the decision per frame instead (``share_rule``, e.g. a learning agent in
:mod:`cosim.gym`): it may also skip the frame or set its data rate and transmit power. With
``members``, only the first ``members`` vehicles run filters and are filtered; the samples of the
others are sent as plain observation frames and their frames are not filtered (background
traffic that loads the channel).

The filters of vehicle *j* in every vehicle draw from the same random stream (spawn key
``(FILTER, j)``): with identical inputs they give identical outputs, so differences between
vehicles' views of *j* come from the radio alone (common random numbers). Each filter holds its
own ``Generator`` on that stream, so when and in which order filters are created does not change
their draws.

With ``awareness.neighbours = "radius"`` or ``"nearest"`` a vehicle runs filters only for the
neighbours it hears (:mod:`cosim.awareness.neighbours`): created on the frame that first
qualifies, retired after ``neighbour_timeout_s``, stepped in the delivery callback itself (no
process per pair). A filter's first generation uses the stream above, so a pair whose filter was
created at its first frame and never retired gives bit for bit the all-pairs result; a
re-created filter (generation g ≥ 1) gets the stream ``(FILTER, j, i, g)``. Their steps feed only
the view log, so they run late, batched across the observers of one vehicle, with the results
and the row order of running them at once (:mod:`cosim.awareness.deferred`).

Why this module is long: the all-pairs and the neighbour-limited bank share the sample, frame
and sharing paths (what a frame carries, the own filter, the view log); split, each path would
be written twice.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import simpy
from numpy.typing import NDArray

from agents.evaluation import RocCurve
from agents.mjpf import MJPF as MJPFFilter
from agents.mjpf import StepResult, SupportCache
from cosim.awareness.deferred import DeferredSteps
from cosim.awareness.evaluation import PairSeries, evaluate_pairs
from cosim.awareness.gaps import GapFill, flush_all, gap_fills
from cosim.awareness.models import ModelSet
from cosim.awareness.neighbours import NeighbourRule, NeighbourTable
from cosim.awareness.plugins import MJPF, DetectorResult, PluginFilter
from cosim.awareness.threshold import mjpf_config, operating_thresholds, plugin_training
from cosim.awareness.views import LinkEstimator, SharedAbnormality, ViewLog, ViewSource
from cosim.engine.hooks import Engine, FrameRequest
from cosim.engine.records import Sample
from cosim.engine.seeds import Purpose
from cosim.net.frames import Frame

ABNORMALITY_PAYLOAD_BYTES = 8
"""θ (2 B, fixed point) + word (2 B) + timestamp (4 B), against 12 B for an observation."""


Evaluation = tuple[list[dict[str, Any]], dict[tuple[int, int], tuple[PairSeries, RocCurve | None]]]


ShareKind = Literal["observations", "abnormality", "skip"]


@dataclass(frozen=True, slots=True)
class ShareDecision:
    """What vehicle *i* sends after its own filter stepped on a sample.

    Attributes
    ----------
    kind : {"observations", "abnormality", "skip"}
        The sample itself, only the sender's θ and word, or no frame at all.
    rate_mbps : float, optional
        Data rate of the frame (Mbps); ``None``: the scenario's.
    tx_power_dbm : float, optional
        Transmit power of the frame (dBm); ``None``: the scenario's.
    """

    kind: ShareKind
    rate_mbps: float | None = None
    tx_power_dbm: float | None = None


ShareRule = Callable[[int, Sample, Any], ShareDecision | None]
"""``(vehicle, sample, own filter's result) → decision``; ``None``: ``awareness.share`` decides."""


ZERO_OBSERVATION = "zero_observation"
"""The live lost-sample policy: each lost sample is fed to the filter as an all-zero observation."""


def step_through_gap(
    filt: Any, index: int, observation: NDArray[np.float64], zero_fill: bool
) -> list[Any]:
    """Advance ``filt`` to sample ``index`` and process ``observation`` there.

    The samples lost since the filter's last step are predicted without observation, or, with
    ``zero_fill``, processed as all-zero observations (what a receiver that took a lost packet's
    empty payload at face value would do: the mechanism that gives the paper's steep AUC drop).
    """
    if not zero_fill:
        return list(filt.step_at(index, observation))
    zeros = np.zeros_like(observation)
    out: list[Any] = []
    for k in range(filt.step_index + 1, index):
        out.extend(filt.step_at(k, zeros))
    out.extend(filt.step_at(index, observation))
    return out


class AwarenessBank:
    """The N × N filters of a run, wired into its :class:`~cosim.engine.kernel.Simulation`.

    The bank is the run's content policy (:class:`cosim.engine.hooks.ContentPolicy`): pass it to
    the :class:`~cosim.engine.kernel.Simulation`, which attaches it; it then filters every sample
    and every delivered frame and decides what each frame carries (``awareness.share``).

    Parameters
    ----------
    models : ModelSet
        One model per member vehicle, in the simulation's order.
    thresholds : sequence of float, optional
        Operating threshold on θ per observed vehicle (default: ``awareness.threshold`` when it
        is a number; see :func:`cosim.awareness.threshold.operating_thresholds`).
    members : int, optional
        The first ``members`` vehicles take part (default: all); see the module docstring.
    share_rule : ShareRule, optional
        Decides each member's frame after its own filter step; where it returns ``None`` (or
        without a rule) ``awareness.share`` decides.
    """

    def __init__(
        self,
        models: ModelSet,
        thresholds: Sequence[float] | None = None,
        *,
        members: int | None = None,
        share_rule: ShareRule | None = None,
    ) -> None:
        self.models = models
        self.thresholds = None if thresholds is None else tuple(float(t) for t in thresholds)
        self.members = members
        self.share_rule = share_rule

    def attach(self, sim: Engine) -> None:
        """Build the filters of ``sim`` and start their processes."""
        models = self.models
        self.sim = sim
        self.env = sim.env
        self.awareness = sim.scenario.awareness
        self.n = len(sim.names) if self.members is None else self.members
        self.columns = models.column_indices()
        if self.thresholds is None:
            self.thresholds = tuple(operating_thresholds(models, self.awareness))
        aw = self.awareness
        self.rule = NeighbourRule(
            aw.neighbours, aw.neighbour_radius_m, aw.neighbour_count, aw.neighbour_timeout_s
        )
        self.limited = self.rule.mode != "all"
        self.filter_counts = {"created": 0, "retired": 0, "live": 0, "peak_live": 0}
        self._support_caches: dict[int, SupportCache] = {}
        """Per observed vehicle: the letters' support of recent R values (exact reuse)."""
        self.filter_log: list[list[Any]] = []
        """Remote filters of the neighbour-limited bank: [observer, observed, generation,
        created_s, retired_s (None while live)]."""
        self._live_rows: dict[tuple[int, int], list[Any]] = {}
        if self.limited:
            self.tables = [NeighbourTable(i, self.n, self.rule) for i in range(self.n)]
            self.remote: list[dict[int, Any]] = [{} for _ in range(self.n)]
            self.filters = [[self._make_filter(sim, i)] for i in range(self.n)]
            self.inboxes = [[simpy.Store(self.env)] for _ in range(self.n)]
            self._count(self.n)
        else:
            self.filters = [
                [self._make_filter(sim, j) for j in range(self.n)] for _ in range(self.n)
            ]
            self.inboxes = [[simpy.Store(self.env) for _ in range(self.n)] for _ in range(self.n)]
            self._count(self.n * self.n)
        self.views = ViewLog()
        self.deferred = (
            DeferredSteps(self.views, self.awareness.lost_samples == ZERO_OBSERVATION)
            if self.limited
            else None
        )
        """Remote MJPF steps of the neighbour-limited bank, run in exact batches."""
        live = self.awareness.lost_samples_live and self.awareness.lost_samples != ZERO_OBSERVATION
        live = live and not self.limited  # the neighbour-limited bank scores from records only
        self.gaps: dict[tuple[int, int], GapFill] = (
            gap_fills(self.n, self.awareness.lost_samples, self.views) if live else {}
        )
        self.links = [LinkEstimator(self.n, self.awareness.adaptive_window) for _ in range(self.n)]
        self.late_frames = 0
        self._evaluation: Evaluation | None = None
        self.sent_kinds = {"observations": 0, "abnormality": 0}
        traffic = sim.scenario.traffic
        self.abnormality_bytes = traffic.header_bytes + ABNORMALITY_PAYLOAD_BYTES
        sim.subscribe_deliveries(self._on_frame)
        for i in range(self.n):
            self.env.process(self._own_filter(i))
            for j in range(0 if self.limited else self.n):
                if j != i:
                    self.env.process(self._remote_filter(i, j))

    def _count(self, created: int, retired: int = 0) -> None:
        counts = self.filter_counts
        counts["created"] += created
        counts["retired"] += retired
        counts["live"] += created - retired
        counts["peak_live"] = max(counts["peak_live"], counts["live"])

    def _make_filter(self, sim: Engine, j: int, observer: int = -1, generation: int = 0) -> Any:
        """Observer-side filter of vehicle ``j``: the MJPF, or the plug-in detector.

        Generation 0 draws from ``(FILTER, j)``; a re-created filter of ``j`` in ``observer``
        from ``(FILTER, j, observer, generation)``.
        """
        model = self.models.models[j]
        key: tuple[str | int, ...] = (sim.names[j],)
        if generation:
            key = (sim.names[j], sim.names[observer], generation)
        rng = sim.streams.generator(Purpose.FILTER, *key)
        if self.awareness.detector == MJPF:
            config = mjpf_config(self.awareness, model)
            cache = self._support_caches.setdefault(j, SupportCache())
            return MJPFFilter(model, self.awareness.n_particles, rng, config, cache)
        training = plugin_training(self.models, self.awareness)[j]
        return PluginFilter(self.awareness.detector, training, model.dt_s, rng)

    def on_sample(self, sample: Sample) -> None:
        """Queue ``sample`` for its vehicle's own filter (which then decides the frame)."""
        if sample.vehicle >= self.n:
            frame_bytes = self.sim.scenario.traffic.frame_bytes
            self.sim.transmit(sample.vehicle, FrameRequest(sample, frame_bytes))
            return
        own = 0 if self.limited else sample.vehicle
        self.inboxes[sample.vehicle][own].put(sample)

    def _on_frame(self, frame: Frame, receiver: int, rx_time_s: float) -> None:
        payload = frame.payload
        sender = frame.sender
        if sender >= self.n or receiver >= self.n:
            return
        if isinstance(payload, Sample):
            position = (float(payload.observation[0]), float(payload.observation[1]))
            self.links[receiver].hear(sender, payload.index, position)
        elif isinstance(payload, SharedAbnormality):
            self.links[receiver].hear(sender, payload.index, None)
        if not self.limited:
            self.inboxes[receiver][sender].put(payload)
        elif isinstance(payload, SharedAbnormality):
            self.views.adopt(receiver, payload, self.env.now)
        elif isinstance(payload, Sample):
            self._neighbour_frame(receiver, sender, payload, position)

    def _neighbour_frame(
        self, i: int, j: int, sample: Sample, position_m: tuple[float, float]
    ) -> None:
        """Neighbour-limited bank: ``j``'s sample reached ``i``; create/step ``i``'s filter of j."""
        now_s = self.env.now
        table = self.tables[i]
        if table.hear(j, now_s, position_m):
            generation = table.track(j, now_s)
            self.remote[i][j] = self._make_filter(self.sim, j, i, generation)
            self._count(1)
            self._live_rows[(i, j)] = [i, j, generation, now_s, None]
            self.filter_log.append(self._live_rows[(i, j)])
        filt = self.remote[i].get(j)
        if filt is None:
            return
        deferred = self.deferred if isinstance(filt, MJPFFilter) else None
        last = filt.step_index if deferred is None else deferred.step_index(filt)
        if sample.index <= last:
            self.late_frames += 1
            return
        observation = sample.observation[self.columns]
        if deferred is not None:
            deferred.add(filt, i, j, now_s, sample.index, observation)
            return
        zero_fill = self.awareness.lost_samples == ZERO_OBSERVATION
        for result in step_through_gap(filt, sample.index, observation, zero_fill):
            self.views.add(i, j, now_s, result, ViewSource.REMOTE_FILTER)

    def _own_filter(self, i: int) -> Generator[simpy.Event, Any, None]:
        filt = self.filters[i][i] if not self.limited else self.filters[i][0]
        inbox = self.inboxes[i][i] if not self.limited else self.inboxes[i][0]
        # the own filter's θ decides nothing when every frame carries observations: then its
        # steps are queued with the remote ones (same model: the observers' filters of i)
        defer = (
            self.deferred
            if isinstance(filt, MJPFFilter)
            and self.awareness.share == "observations"
            and self.share_rule is None
            else None
        )
        while True:
            sample: Sample = yield inbox.get()
            own: StepResult | DetectorResult | None = None
            if defer is not None:
                observation = sample.observation[self.columns]
                source = ViewSource.OWN_FILTER
                defer.add(filt, i, i, self.env.now, sample.index, observation, source)
            else:
                results = filt.step_at(sample.index, sample.observation[self.columns])
                for result in results:
                    self.views.add(i, i, self.env.now, result, ViewSource.OWN_FILTER)
                own = results[-1]
            if self.limited:
                position = (float(sample.observation[0]), float(sample.observation[1]))
                retired = self.tables[i].own_sample(self.env.now, position)
                for j in retired:
                    del self.remote[i][j]
                    self._live_rows.pop((i, j))[4] = self.env.now
                self._count(0, len(retired))
            self._share(i, sample, own)

    def _share(self, i: int, sample: Sample, own: StepResult | DetectorResult | None) -> None:
        """Send ``i``'s frame for ``sample`` (``own``: its filter's result, None if deferred)."""
        decision = self.share_rule(i, sample, own) if self.share_rule is not None else None
        if decision is None:
            position = (float(sample.observation[0]), float(sample.observation[1]))
            good = self._send_observations(i, sample.index, position)
            decision = ShareDecision("observations" if good else "abnormality")
        self.sent_kinds[decision.kind] = self.sent_kinds.get(decision.kind, 0) + 1
        if decision.kind == "skip":
            return
        payload: object = sample
        size_bytes = self.sim.scenario.traffic.frame_bytes
        if decision.kind == "abnormality":
            if own is None:
                raise RuntimeError("an abnormality frame needs the own filter's result")
            payload = SharedAbnormality(i, sample.index, sample.time_s, own.theta, own.word)
            size_bytes = self.abnormality_bytes
        self.sim.transmit(
            i,
            FrameRequest(
                payload,
                size_bytes,
                rate_mbps=decision.rate_mbps,
                tx_power_dbm=decision.tx_power_dbm,
            ),
        )

    def _send_observations(self, i: int, index: int, position_m: tuple[float, float]) -> bool:
        share = self.awareness.share
        if share == "observations":
            return True
        if share == "abnormality":
            return False
        links = self.links[i]
        good = (
            links.worst_loss_ratio(i, index) < self.awareness.adaptive_loss_ratio
            and links.farthest_m(i, position_m) < self.awareness.adaptive_distance_m
        )
        return good or index % self.awareness.adaptive_probe_every == 0

    def _remote_filter(self, i: int, j: int) -> Generator[simpy.Event, Any, None]:
        filt = self.filters[i][j]
        inbox = self.inboxes[i][j]
        while True:
            payload = yield inbox.get()
            if isinstance(payload, SharedAbnormality):
                self.views.adopt(i, payload, self.env.now)
                if self.gaps:
                    self.gaps[(i, j)].report(payload.index, payload.theta, self.env.now)
                continue
            if payload.index <= filt.step_index:
                self.late_frames += 1  # cannot happen with one FIFO queue per sender
                continue
            observation = payload.observation[self.columns]
            zero_fill = self.awareness.lost_samples == ZERO_OBSERVATION
            for result in step_through_gap(filt, payload.index, observation, zero_fill):
                self.views.add(i, j, self.env.now, result, ViewSource.REMOTE_FILTER)
                if self.gaps:
                    self.gaps[(i, j)].report(result.step, result.theta, self.env.now)

    def pairs(self) -> list[tuple[int, int]]:
        """(observer, observed) pairs that have a θ in the view log, in order."""
        views = self.views.columns()
        seen = np.unique(views["observer"].astype(np.int64) * self.n + views["observed"])
        return [(int(k) // self.n, int(k) % self.n) for k in seen]

    def evaluate(self) -> Evaluation:
        """Detection metrics and curves of every pair (see :func:`evaluate_pairs`)."""
        if self._evaluation is None:
            if self.gaps:  # the run is over: samples lost after the last frame are filled now
                flush_all(self.gaps, self.sim.samples.columns())
            self._evaluation = evaluate_pairs(
                self.views.columns(),
                self.sim.samples.columns(),
                self.sim.names[: self.n],
                self.thresholds or (),
                consecutive=self.awareness.detection_samples,
                window=self.awareness.evaluation_samples,
                policy=self.awareness.lost_samples,
                pairs=self.pairs() if self.limited else None,
                live=bool(self.gaps),
            )
        return self._evaluation
