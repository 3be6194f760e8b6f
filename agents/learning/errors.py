"""Typed errors of the learning subpackage."""

from __future__ import annotations


class LearningError(ValueError):
    """Training data or a training parameter is not what the learner expects."""


class ModelFormatError(ValueError):
    """A model file is of another format version, corrupt, truncated or inconsistent."""
