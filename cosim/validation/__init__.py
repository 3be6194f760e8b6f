"""Validation of cosim against published models and simulations (see docs/validation-*.md)."""
