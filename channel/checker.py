"""A checker for channel plug-ins: does a model give a run what it relies on?

Like Gymnasium's environment checker, :func:`check_model` builds a model with the given
parameters and exercises it on synthetic links, collecting every failure (an *error*: a run
would be wrong or stop) and every suspicious behaviour (a *warning*). It checks:

- it builds (registered name or ``"package.module:Class"``) with the parameters;
- output shape and dtype for 1 and for many receivers; finite values, and non-negative
  linear gains;
- fading: sample mean of ζ within 5 standard errors of 1 (40 000 draws; a false alarm
  probability of 6·10⁻⁷ for a correct model); shadowing is exempt;
- determinism: the same random stream (or seed of the link state) gives the same values;
- no global random state: values do not change when ``numpy.random``'s and ``random``'s
  global states change, and the call leaves both untouched;
- path loss non-decreasing in distance — a **warning** only: two-ray interference is
  legitimately non-monotone.

``cosim channels --check SPEC [--param key=value ...]`` prints the report.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from channel.errors import ChannelParameterError
from channel.link_state import LinkState
from channel.reception import as_reception_model
from channel.registry import STAGES, build, resolve
from channel.stages import LinkBatch, is_link_fading

FREQ_HZ = 5.9e9
MANY = 64
MEAN_DRAWS = 40_000
MEAN_Z = 5.0
SEED = 20240613


@dataclass
class CheckReport:
    """What :func:`check_model` found.

    Attributes
    ----------
    spec, stage : str
        The model checked and its stage.
    errors, warnings : list of str
        Failures that break a run, and suspicious behaviour.
    passed : list of str
        The checks that passed.
    """

    spec: str
    stage: str
    errors: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    passed: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """No errors (warnings allowed)."""
        return not self.errors

    def __str__(self) -> str:
        lines = [f"{self.stage} model {self.spec}: {'OK' if self.ok else 'FAILED'}"]
        lines += [f"  ok       {p}" for p in self.passed]
        lines += [f"  warning  {w}" for w in self.warnings]
        lines += [f"  error    {e}" for e in self.errors]
        return "\n".join(lines)


def stage_of(spec: str) -> str:
    """The stage a model class belongs to, from the methods it has."""
    reasons: list[str] = []
    for stage in STAGES:
        try:
            resolve(stage, spec)
        except ChannelParameterError as exc:
            reasons += [msg for _, msg in exc.problems if msg not in reasons]
            continue
        return stage
    raise ChannelParameterError([("model", "; ".join(reasons))])


def check_model(
    spec: str, params: Mapping[str, object] | None = None, stage: str | None = None
) -> CheckReport:
    """Check the model ``spec`` built with ``params`` (see the module docstring).

    Parameters
    ----------
    spec : str
        Registered name or ``"package.module:Class"``.
    params : mapping, optional
        Parameter values.
    stage : str, optional
        The stage; inferred from the class's methods when omitted.

    Returns
    -------
    CheckReport
    """
    try:
        stage = stage or stage_of(spec)
        build(stage, spec, params or {})
    except ChannelParameterError as exc:
        report = CheckReport(spec, stage or "?")
        report.errors += [f"does not build: {key}: {msg}" for key, msg in exc.problems]
        return report
    report = CheckReport(spec, stage)

    def fresh() -> Any:
        return build(stage, spec, params or {})

    checks: dict[str, Callable[[CheckReport, Callable[[], Any]], None]] = {
        "path_loss": _check_path_loss,
        "shadowing": _check_link_stage,
        "fading": _check_link_stage if is_link_fading(fresh()) else _check_v1_fading,
        "reception": _check_reception,
        "post_reception": _check_post_reception,
    }
    saved_np, saved_py = np.random.get_state(), random.getstate()  # noqa: NPY002
    try:
        checks[stage](report, fresh)
    except Exception as exc:  # the model under test may raise anything
        report.errors.append(f"raised {type(exc).__name__}: {exc}")
    finally:  # a model that uses the global state must not leave the caller's changed
        np.random.set_state(saved_np)  # noqa: NPY002
        random.setstate(saved_py)
    return report


def _rng(seed: int) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(seed))


def _values(report: CheckReport, what: str, out: Any, size: int, non_negative: bool) -> Any:
    """``out`` as float64 if it has shape (size,) and valid values, else ``None`` (errors noted)."""
    arr = np.asarray(out)
    if arr.shape != (size,):
        report.errors.append(f"{what}: returned shape {arr.shape}, expected ({size},)")
        return None
    if not np.issubdtype(arr.dtype, np.floating):
        report.errors.append(f"{what}: returned dtype {arr.dtype}, expected a float dtype")
        return None
    arr = arr.astype(np.float64)
    if not np.isfinite(arr).all():
        report.errors.append(
            f"{what}: returned {np.count_nonzero(~np.isfinite(arr))} non-finite value(s)"
        )
        return None
    if non_negative and (arr < 0).any():
        report.errors.append(f"{what}: returned {np.count_nonzero(arr < 0)} negative gain(s)")
        return None
    return arr


def _global_state() -> tuple[Any, Any]:
    return np.random.get_state(legacy=False), random.getstate()  # noqa: NPY002


def _no_global_state(report: CheckReport, draw: Callable[[], Any]) -> None:
    """Same values under two different global states; the call leaves them untouched."""
    np.random.seed(1)  # noqa: NPY002
    random.seed(1)
    before = _global_state()
    first = np.asarray(draw())
    after = _global_state()
    np.random.seed(2)  # noqa: NPY002
    random.seed(2)
    second = np.asarray(draw())
    if not np.array_equal(first, second, equal_nan=True):
        report.errors.append("uses global random state: values change with numpy.random.seed")
    elif str(before) != str(after):
        report.errors.append("touches global random state (numpy.random or random)")
    else:
        report.passed.append("no global random state")


def _check_path_loss(report: CheckReport, fresh: Callable[[], Any]) -> None:
    model = fresh()
    one = _values(
        report, "gain_db, 1 receiver", model.gain_db(np.array([100.0]), FREQ_HZ), 1, False
    )
    d = np.geomspace(1.0, 3000.0, 400)
    given = d.copy()
    many = _values(report, f"gain_db, {d.size} receivers", model.gain_db(d, FREQ_HZ), d.size, False)
    if not np.array_equal(d, given):
        report.errors.append("gain_db modified its distance_m argument")
    if one is None or many is None:
        return
    report.passed.append("shapes and dtypes for 1 and many receivers; finite values")
    again = np.asarray(fresh().gain_db(d.copy(), FREQ_HZ), dtype=np.float64)
    if np.array_equal(again, many):
        report.passed.append("deterministic")
    else:
        report.errors.append("gain_db is not a deterministic function of distance")
    rises = np.flatnonzero(np.diff(many) > 1e-9)
    if rises.size:
        k = int(rises[0])
        report.warnings.append(
            f"path gain rises with distance at {rises.size} of {d.size - 1} steps, e.g. "
            f"{many[k]:.2f} dB at {d[k]:.1f} m → {many[k + 1]:.2f} dB at {d[k + 1]:.1f} m "
            "(fine for two-ray interference; otherwise a bug)"
        )
    else:
        report.passed.append("path gain non-increasing in distance (1 m to 3 km)")


def _mean_check(report: CheckReport, zeta: Any) -> None:
    """E[ζ] = 1 within :data:`MEAN_Z` standard errors; ``zeta`` (groups, draws), groups independent.

    The standard error comes from the spread of the group means, so draws correlated in time
    within a group (one link over many updates) do not make it too small.
    """
    n = zeta.size
    means = zeta.mean(axis=1)
    mean = float(means.mean())
    se = float(means.std(ddof=1)) / np.sqrt(means.size)
    z = (mean - 1.0) / se if se > 0 else (0.0 if mean == 1.0 else np.inf)
    if abs(z) > MEAN_Z:
        report.errors.append(
            f"mean power gain {mean:.4f} over {n} draws is {abs(z):.1f} standard errors from 1 "
            "(fading must keep E[ζ] = 1; put mean offsets in path loss or shadowing)"
        )
    else:
        report.passed.append(f"mean power gain {mean:.4f} ≈ 1 ({n} draws, {abs(z):.1f} SE)")


def _check_v1_fading(report: CheckReport, fresh: Callable[[], Any]) -> None:
    model = fresh()
    one = _values(report, "power_gain(rng, 1)", model.power_gain(_rng(SEED), 1), 1, True)
    many = _values(
        report,
        f"power_gain(rng, {MANY})",
        model.power_gain(_rng(SEED), MANY),
        MANY,
        True,
    )
    if one is None or many is None:
        return
    report.passed.append("shapes and dtypes for 1 and many receivers; finite, non-negative")
    again = np.asarray(fresh().power_gain(_rng(SEED), MANY))
    if np.array_equal(again, many):
        report.passed.append("deterministic for a given stream")
    else:
        report.errors.append("two equal streams gave different gains")
    _no_global_state(report, lambda: fresh().power_gain(_rng(SEED), MANY))
    zeta = _values(
        report,
        f"power_gain(rng, {MEAN_DRAWS})",
        model.power_gain(_rng(SEED + 1), MEAN_DRAWS),
        MEAN_DRAWS,
        True,
    )
    if zeta is not None:
        _mean_check(report, zeta[:, None])


def _batch(n: int, time_s: float, rng: np.random.Generator) -> LinkBatch:
    pos = rng.uniform(-300.0, 300.0, (n, 2)) + np.array([time_s * 20.0, 0.0])
    tx = np.array([time_s * 25.0, 3.0])
    return LinkBatch(
        time_s=time_s,
        tx_key=7,
        rx_keys=np.arange(100, 100 + n, dtype=np.int64),
        distance_m=np.maximum(np.hypot(*(pos - tx).T), 1.0),
        tx_speed_mps=25.0,
        rx_speed_mps=rng.uniform(0.0, 35.0, n),
        tx_position_m=tx,
        rx_position_m=pos,
        freq_hz=FREQ_HZ,
        tx_travelled_m=time_s * 25.0,
        rx_travelled_m=np.full(n, time_s * 20.0),
    )


def _run_link_stage(model: Any, n: int, steps: int, seed: int) -> list[Any]:
    shadow = callable(getattr(model, "link_shadow_db", None))
    state = LinkState(tuple(getattr(model, "state_fields", ())), seed, 0, reciprocal=shadow)
    method = next(
        getattr(model, m)
        for m in ("link_shadow_db", "link_power_gain", "link_losses")
        if callable(getattr(model, m, None))
    )
    rng = _rng(seed)
    out = []
    for k in range(steps):
        links = _batch(n, 0.1 * k, rng)
        out.append(method(links, state.rows(links.tx_key, links.rx_keys)))
    return out


def _check_link_stage(report: CheckReport, fresh: Callable[[], Any]) -> None:
    model = fresh()
    shadow = callable(getattr(model, "link_shadow_db", None))
    if not isinstance(getattr(model, "state_fields", None), tuple):
        report.errors.append("state_fields must be a tuple of field names (may be empty)")
        return
    name = "link_shadow_db" if shadow else "link_power_gain"
    for n in (1, MANY):
        for k, out in enumerate(_run_link_stage(model, n, 3, SEED)):
            if _values(report, f"{name}, {n} receiver(s), update {k}", out, n, not shadow) is None:
                return
    report.passed.append(
        "shapes and dtypes for 1 and many receivers over 3 updates; finite"
        + ("" if shadow else ", non-negative")
    )
    first = _run_link_stage(fresh(), MANY, 3, SEED)
    second = _run_link_stage(fresh(), MANY, 3, SEED)
    if all(np.array_equal(a, b) for a, b in zip(first, second, strict=True)):
        report.passed.append("deterministic for a given seed of the link state")
    else:
        report.errors.append("two link states with the same seed gave different values")
    _no_global_state(report, lambda: np.concatenate(_run_link_stage(fresh(), MANY, 2, SEED)))
    if not shadow:
        links, steps = 200, MEAN_DRAWS // 200
        over = np.concatenate(_run_link_stage(fresh(), links, steps, SEED + 2))
        zeta = _values(report, name, over, links * steps, True)
        if zeta is not None:
            _mean_check(report, zeta.reshape(steps, links).T)


def _check_post_reception(report: CheckReport, fresh: Callable[[], Any]) -> None:
    if not isinstance(getattr(fresh(), "state_fields", None), tuple):
        report.errors.append("state_fields must be a tuple of field names (may be empty)")
        return
    for n in (1, MANY):
        for k, out in enumerate(_run_link_stage(fresh(), n, 3, SEED)):
            arr = np.asarray(out)
            if arr.shape != (n,) or arr.dtype != np.bool_:
                report.errors.append(
                    f"link_losses, {n} receiver(s), update {k}: shape {arr.shape} and dtype "
                    f"{arr.dtype}, expected ({n},) of bool"
                )
                return
    report.passed.append("shapes and dtypes for 1 and many receivers over 3 updates")
    first = _run_link_stage(fresh(), MANY, 3, SEED)
    second = _run_link_stage(fresh(), MANY, 3, SEED)
    if all(np.array_equal(a, b) for a, b in zip(first, second, strict=True)):
        report.passed.append("deterministic for a given seed of the link state")
    else:
        report.errors.append("two link states with the same seed gave different values")
    _no_global_state(report, lambda: np.concatenate(_run_link_stage(fresh(), MANY, 2, SEED)))


def _check_reception(report: CheckReport, fresh: Callable[[], Any]) -> None:
    model = as_reception_model(fresh())  # a version-1 plug-in is checked through its adapter
    sensitivity = float(model.rate_sensitivity_dbm(6.0))
    if not np.isfinite(sensitivity):
        report.errors.append(
            f"rate_sensitivity_dbm(6) = {sensitivity}, expected a finite dBm value"
        )
    for n in (1, MANY):
        power = np.linspace(-100.0, -60.0, n)
        out = model.decide(power, np.zeros(n), 6.0, 100, _rng(SEED))
        for attr, kinds in (("decoded", "b"), ("cause", "iu"), ("sinr_db", "f")):
            value = np.asarray(getattr(out, attr, None))
            if value.shape != (n,) or value.dtype.kind not in kinds:
                report.errors.append(
                    f"decide with {n} receiver(s): {attr} has shape {value.shape} and dtype "
                    f"{value.dtype}, expected ({n},) of kind {kinds!r}"
                )
    if report.errors:
        return
    report.passed.append("shapes and dtypes for 1 and many receivers")
    n = MANY
    power = np.linspace(-100.0, -60.0, n)
    a = fresh().decide(power, np.zeros(n), 6.0, 100, _rng(SEED))
    b = fresh().decide(power, np.zeros(n), 6.0, 100, _rng(SEED))
    if np.array_equal(a.decoded, b.decoded) and np.array_equal(a.cause, b.cause):
        report.passed.append("deterministic for a given stream")
    else:
        report.errors.append("two equal streams gave different decisions")
    _no_global_state(
        report,
        lambda: fresh().decide(power, np.zeros(n), 6.0, 100, _rng(SEED)).decoded,
    )
