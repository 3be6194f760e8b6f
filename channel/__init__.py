"""Pluggable radio channel models: path loss, fading and reception (NumPy/SciPy only).

Typical use by the MAC/PHY, one call per transmitted frame over all its receivers::

    channel = Channel.from_names("friis", "rician", "threshold", fading_params={"k_factor": 3})
    rx_dbm = channel.rx_power_dbm(tx_power_dbm, distance_m, freq_hz, rng)
    outcome = channel.decide(rx_dbm, interference_mw, rate_mbps, frame_bytes, rng)
"""

from channel.errors import ChannelParameterError, UnknownModelError
from channel.link import Channel
from channel.listing import catalogue, describe
from channel.protocols import FadingModel, LossCause, PathLossModel, Reception, ReceptionModel
from channel.registry import available, build, parameters, register, register_model, resolve

__all__ = [
    "Channel",
    "ChannelParameterError",
    "FadingModel",
    "LossCause",
    "PathLossModel",
    "Reception",
    "ReceptionModel",
    "UnknownModelError",
    "available",
    "build",
    "catalogue",
    "describe",
    "parameters",
    "register",
    "register_model",
    "resolve",
]
