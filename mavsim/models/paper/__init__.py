"""The ``paper`` model (docs/model.md 3.3): groups that vote, split and fly landmark legs.

:mod:`~mavsim.models.paper.des` and :mod:`~mavsim.models.paper.mav` are its SimPy
engine, :mod:`~mavsim.models.paper.fast` its vectorised engine.
"""
