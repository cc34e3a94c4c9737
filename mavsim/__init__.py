"""mavsim: swarms of Micro Aerial Vehicles that navigate by landmarks and vote.

A discrete-event simulator (SimPy) of the model of Barbeau, Garcia-Alfaro, Kranakis and
Santos, "GPS-Free, Error Tolerant Path Planning for Swarms of Micro Aerial Vehicles with
Quality Amplification", Sensors 21(14):4731, 2021 (doi:10.3390/s21144731), with the
closed-form theory beside it.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mavsim")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
