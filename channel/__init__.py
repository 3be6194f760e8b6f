"""Pluggable radio channel models: path loss, shadowing, fading, reception, post-reception.

NumPy/SciPy only. Stateless (v1) and stateful (v2: time, vehicle ids, kinematics) stage
Protocols; see ``docs/channel-models.md``.

Typical use by the MAC/PHY, one call per transmitted frame over all its receivers::

    channel = Channel.from_names("friis", "rician", "threshold", fading_params={"k_factor": 3})
    rx_dbm = channel.rx_power_dbm(tx_power_dbm, distance_m, freq_hz, rng)
    outcome = channel.decide(rx_dbm, interference_mw, rate_mbps, frame_bytes, rng)
"""

from channel.checker import CheckReport, check_model
from channel.errors import ChannelParameterError, ChannelStageError, UnknownModelError
from channel.gilbert_elliott import PostReceptionModel
from channel.link import Channel
from channel.link_state import LinkRows, LinkState, vehicle_key, vehicle_keys
from channel.listing import catalogue, describe
from channel.protocols import FadingModel, LossCause, PathLossModel, Reception, ReceptionModel
from channel.registry import available, build, parameters, register, register_model, resolve
from channel.stages import LinkBatch, LinkFadingModel, ShadowingModel, StatelessFading

__all__ = [
    "Channel",
    "ChannelParameterError",
    "ChannelStageError",
    "CheckReport",
    "FadingModel",
    "LinkBatch",
    "LinkFadingModel",
    "LinkRows",
    "LinkState",
    "LossCause",
    "PathLossModel",
    "PostReceptionModel",
    "Reception",
    "ReceptionModel",
    "ShadowingModel",
    "StatelessFading",
    "UnknownModelError",
    "available",
    "build",
    "catalogue",
    "check_model",
    "describe",
    "parameters",
    "register",
    "register_model",
    "resolve",
    "vehicle_key",
    "vehicle_keys",
]
