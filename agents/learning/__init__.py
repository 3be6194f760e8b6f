"""Offline learning of a switching DBN: normalisation, null-force filter, GNG-U, words, model."""

from agents.learning.errors import LearningError, ModelFormatError
from agents.learning.gng import Codebook, GNGConfig, GrowingNeuralGas, fit_gng
from agents.learning.model import FORMAT_VERSION, DBNModel
from agents.learning.normalisation import Bounds, fit_bounds, generalised_states
from agents.learning.train import TrainConfig, train

__all__ = [
    "FORMAT_VERSION",
    "Bounds",
    "Codebook",
    "DBNModel",
    "GNGConfig",
    "GrowingNeuralGas",
    "LearningError",
    "ModelFormatError",
    "TrainConfig",
    "fit_bounds",
    "fit_gng",
    "generalised_states",
    "train",
]
