"""taichi-gcm: bonded rigid spherical particles with the 3D generalized contact model
(3D-GCM, Monteiro Azevedo & Lemos) for rock fracture, on Taichi.

Importing the package does not initialise Taichi; see ``taichi_gcm.backend.init``.
"""
from .errors import BlowUpError, CapacityError, GcmError, InputError
from .materials import PARAMETER_SETS, Material, parameter_set

__version__ = "0.2.0"   # the one place; pyproject.toml reads it

__all__ = ["BlowUpError", "CapacityError", "GcmError", "InputError", "Material", "PARAMETER_SETS",
           "parameter_set", "__version__"]
