"""The simulation engines: named random streams, the SimPy engine and the vectorised engine."""
