"""The ``mavsim-java`` model (docs/model.md 3.4): the original program's synchronous rounds.

:mod:`~mavsim.models.java.des` is its SimPy engine, :mod:`~mavsim.models.java.fast` its
vectorised engine.
"""
