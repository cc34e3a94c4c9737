"""The simulation models, one package each, and the registry that names them.

:mod:`mavsim.models.paper` and :mod:`mavsim.models.java` each own their discrete-event
process code (``des``) and their vectorised code (``fast``); :mod:`mavsim.models.registry`
maps a scenario's ``model`` to them, so engines and commands look a model up instead of
comparing its name. The machinery the models share lives in :mod:`mavsim.sim`.
"""

from mavsim.models.registry import SimModel, get_model

__all__ = ["SimModel", "get_model"]
