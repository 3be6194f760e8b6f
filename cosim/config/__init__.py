"""Configuration: the scenario schema, its sections, validation and ``--set`` overrides."""
