"""Run-time checks of what a stage returned: one shape test and one finiteness test per call.

A plug-in that returns NaN gains would otherwise give 0 % loss silently (NaN compares false
against every threshold) and a wrong shape a traceback deep in the medium; these checks turn
both, and any exception the model raises, into one :class:`~channel.errors.ChannelStageError`
naming the model, the stage and what was wrong.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from channel.errors import ChannelStageError
from channel.protocols import FloatArray


def model_name(model: object) -> str:
    """``package.module:Class`` of a model instance."""
    cls = type(model)
    return f"{cls.__module__}:{cls.__qualname__}"


def shaped(stage: str, model: object, values: Any, size: int) -> FloatArray:
    """``values`` as a float64 array after checking its shape is ``(size,)`` (and only that:
    the caller checks the values, e.g. with :func:`checked`).

    Raises
    ------
    ChannelStageError
    """
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ChannelStageError(
            stage, model_name(model), f"returned {type(values).__name__}, not numbers: {exc}"
        ) from exc
    if arr.shape != (size,):
        raise ChannelStageError(
            stage, model_name(model), f"returned shape {arr.shape}, expected ({size},)"
        )
    return arr


def checked(
    stage: str,
    model: object,
    values: Any,
    size: int,
    *,
    non_negative: bool = False,
) -> FloatArray:
    """``values`` as a float64 array after checking its shape is ``(size,)`` and it is finite.

    Parameters
    ----------
    stage : str
        Stage name, for the message.
    model : object
        The model that produced ``values``, for the message.
    values : array_like
        What the model returned.
    size : int
        Expected length.
    non_negative : bool
        Also require every value ≥ 0 (linear power gains).

    Raises
    ------
    ChannelStageError
    """
    arr = shaped(stage, model, values, size)
    # one reduction on the good path: a NaN or ±inf anywhere makes the sum non-finite (a sum
    # of finite gains or dB values cannot overflow)
    if not math.isfinite(np.add.reduce(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        example = arr[~np.isfinite(arr)][0]
        raise ChannelStageError(
            stage,
            model_name(model),
            f"returned {bad} non-finite value(s) of {size}, e.g. {example}",
        )
    if non_negative and size and np.minimum.reduce(arr) < 0.0:
        _negative(stage, model, arr)
    return arr


def _negative(stage: str, model: object, arr: FloatArray) -> None:
    bad = int(np.count_nonzero(arr < 0.0))
    raise ChannelStageError(
        stage,
        model_name(model),
        f"returned {bad} negative power gain(s) of {arr.shape[0]}, e.g. {arr[arr < 0.0][0]}",
    )


def call(stage: str, model: object, method: Callable[..., Any], *args: Any) -> Any:
    """``method(*args)``, any exception but a :class:`ChannelStageError` re-raised as one."""
    try:
        return method(*args)
    except ChannelStageError:
        raise
    except Exception as exc:  # a plug-in's failure, whatever it is, stops the run in one line
        raise ChannelStageError(
            stage, model_name(model), f"raised {type(exc).__name__}: {exc}"
        ) from exc
