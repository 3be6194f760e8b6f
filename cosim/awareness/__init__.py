"""Collective awareness: learned models, the bank of MJPFs in every vehicle, detection quality."""
