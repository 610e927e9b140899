"""undulate: a planar viscoelastic Cosserat rod swimming in resistive-force fluid.

Reproduces the simulations of L. Deutz (2024), "Gait Modulation of Undulatory
Microswimmers through the Lens of Optimality".
"""

__version__ = "0.1.0"

from .model.parameters import NUMERICS_VERSION, ParameterError, Parameters, make_parameters  # noqa: E402

__all__ = ["__version__", "NUMERICS_VERSION", "ParameterError", "Parameters", "make_parameters"]
