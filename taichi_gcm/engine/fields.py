"""Taichi element types and the kernel annotations of the two storages of the hot arrays.

The packed arrays themselves are declared in schema.py. Every array starts as a
``ti.ndarray`` (one compiled kernel serves every scene). The fixed-shape arrays the step
reads and writes most (``schema.HOT_MODEL``, ``HOT_STATE``) can instead live in Taichi
fields (``Solver(storage="fields")``, the default for large scenes; AoS or SoA order,
model.to_fields): a field's shape and address are compile-time constants, so each access
is a constant offset instead of a reload of the array's pointer and strides, which made
the whole step x1.3-1.4 faster on the CPU (docs/performance.md, optimisation 4), at the
price of compiling the kernels for each set of field shapes. The kernels are built once
per storage from one body (``kernels.make_advance``, ``contacts.make_build_contacts``):
``ND_HOT`` and ``FIELD_HOT`` hold the annotations of the hot arguments.

``StepModel`` and ``StepState`` are the step kernel's arrays as two records: kernels.advance
packs its arguments into them by name and passes them to its phases as ``ti.template()``
(records made at compile time of the kernel's own arguments, so the phases read each array
by name and compile to the same code as with flat argument lists).
"""
from collections import namedtuple
from types import SimpleNamespace

import taichi as ti

from taichi_gcm.engine.schema import ARRAYS

f64 = ti.f64
vec3 = ti.types.vector(3, f64)
vec2 = ti.types.vector(2, f64)
vec6 = ti.types.vector(6, f64)

nd_f = ti.types.ndarray(dtype=f64, ndim=1)
nd_f2 = ti.types.ndarray(dtype=f64, ndim=2)
nd_f3 = ti.types.ndarray(dtype=f64, ndim=3)
nd_i = ti.types.ndarray(dtype=ti.i32, ndim=1)
nd_i2 = ti.types.ndarray(dtype=ti.i32, ndim=2)
nd_i3 = ti.types.ndarray(dtype=ti.i32, ndim=3)
nd_v3_2 = ti.types.ndarray(dtype=vec3, ndim=2)

# storage of the hot arrays: the annotations of their kernel arguments
ND_HOT = SimpleNamespace(f2=nd_f2, f3=nd_f3, i=nd_i, i2=nd_i2, i3=nd_i3, v3_2=nd_v3_2)
FIELD_HOT = SimpleNamespace(**{k: ti.template() for k in vars(ND_HOT)})
STORAGES = {"ndarray": ND_HOT, "fields": FIELD_HOT}
TI_DTYPES = {"f64": ti.f64, "i32": ti.i32}

# every Model array and every State array of schema.ARRAYS, by name (None: one a kernel does
# not take, e.g. the phase kernels of benchmarks/profile_step.py)
_MODEL = tuple(a.name for a in ARRAYS if a.owner == "model")
_STATE = tuple(a.name for a in ARRAYS if a.owner == "state")
StepModel = namedtuple("StepModel", _MODEL, defaults=(None,) * len(_MODEL))
StepState = namedtuple("StepState", _STATE, defaults=(None,) * len(_STATE))
