"""The run engine: one SimPy environment, its random streams, processes and records."""
