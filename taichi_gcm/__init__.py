"""taichi-gcm: bonded rigid spherical particles with the 3D generalized contact model
(3D-GCM, Monteiro Azevedo & Lemos) for rock fracture, on Taichi.

Importing the package does not initialise Taichi; see ``taichi_gcm.engine.backend.init``.

One call runs a lab test (the run of ``taichi-gcm run``) and returns a ``LabResult``::

    res = taichi_gcm.run_test("uniaxial", assembly="tiny", params="GCM-A1", out="runs/demo")
    res.E_GPa, res.peak_MPa, res.stress_strain(), res.crack_maps
    taichi_gcm.load_result("runs/demo")          # the same LabResult from a run directory

``run_test``, ``load_result`` and ``LabResult`` live in ``taichi_gcm.api``, imported on
first use so that ``import taichi_gcm`` stays light.
"""
from taichi_gcm.errors import BlowUpError, CapacityError, GcmError, InputError
from taichi_gcm.materials import PARAMETER_SETS, Material, parameter_set

from taichi_gcm.version import __version__

__all__ = ["BlowUpError", "CapacityError", "GcmError", "InputError", "LabResult", "Material", "PARAMETER_SETS",
           "load_result", "parameter_set", "run_test", "__version__"]

_API = ("LabResult", "load_result", "run_test")


def __getattr__(name):
    if name in _API:
        from taichi_gcm import api
        return getattr(api, name)
    raise AttributeError(f"module 'taichi_gcm' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_API))
