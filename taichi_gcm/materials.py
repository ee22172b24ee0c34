"""Micro-parameters of the 3D-GCM bond (paper Table 1, SPEC section 6).

The Table 1 sets are read from the packaged ``specimens/lac_du_bonnet.toml`` (the one
place their numbers are written; user parameter files go through the validating reader,
specimen.load_parameter_sets). All values here are SI (Pa). ``E_tension`` and ``E_compression`` are the contact modulus
``E_c`` of eq. 19 used when a local point is in tension (``U < 0``) or compression
(``U >= 0``); sets with one modulus have them equal. ``Ks = eta * Kn(compression)``.
The softening law's parameters (fracture energies, partial bonding, compressive cap;
engine/laws/softening.py, docs/engine.md "Softening point law") default to the brittle law of
the paper: the Table 1 sets leave them at their defaults.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, replace

from taichi_gcm.errors import InputError
from taichi_gcm.resources import package_dir

if sys.version_info >= (3, 11):
    import tomllib
else:                                   # Python 3.10: the same parser from PyPI
    import tomli as tomllib


@dataclass(frozen=True)
class Material:
    """Micro-parameters of a bonded-particle material (SI units).

    E_tension, E_compression : contact modulus E_c [Pa] (eq. 19) in tension / compression
    eta       : Ks / Kn [-]
    sigma_t   : bond tensile strength [Pa] (eq. 20)
    tau       : bond shear strength (cohesion) [Pa] (eq. 20)
    mu        : friction coefficient of local points and unbonded contacts [-]
    density   : rock density [kg/m3], used in dynamic mode only
    name      : label of the set (e.g. "GCM-A1")
    G_f1, G_f2 : mode I / mode II fracture energy of the bond's cement [J/m2] (softening.py;
                0 and 0 without a cap: the paper's brittle law, bit for bit)
    slit_fraction : fraction of local points that start unbonded (POINT_SLIT: compression
                and friction only), drawn per point from the scene seed, in [0, 1)
    slit_gapped_fraction : fraction of the gapped bonds (spheres apart when bonded,
                d0 > R_A + R_B) left wholly unbonded (every point POINT_SLIT), in [0, 1]
    sigma_c   : compressive cap [Pa] of the friction term of the intact points' shear
                strength, ``Fs_j + mu min(Fn_j, sigma_c w_j pi Rb^2)`` (None: no cap)
    """

    E_tension: float
    E_compression: float
    eta: float
    sigma_t: float
    tau: float
    mu: float
    density: float = 2650.0
    name: str = "custom"
    G_f1: float = 0.0
    G_f2: float = 0.0
    slit_fraction: float = 0.0
    sigma_c: float | None = None
    slit_gapped_fraction: float = 0.0

    def __post_init__(self):
        for key in ("E_tension", "E_compression", "eta", "sigma_t", "tau", "density"):
            value = getattr(self, key)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InputError(f"material {self.name!r}: {key} must be a finite number > 0, got {value!r}")
        if not isinstance(self.mu, (int, float)) or not math.isfinite(self.mu) or self.mu < 0:
            raise InputError(f"material {self.name!r}: mu must be a finite number >= 0, got {self.mu!r}")
        for key in ("G_f1", "G_f2"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise InputError(f"material {self.name!r}: {key} must be a finite number >= 0 [J/m2], got {value!r}")
        f = self.slit_fraction
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or not 0 <= f < 1:
            raise InputError(f"material {self.name!r}: slit_fraction must be a number in [0, 1), got {f!r}")
        g = self.slit_gapped_fraction
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not math.isfinite(g) or not 0 <= g <= 1:
            raise InputError(f"material {self.name!r}: slit_gapped_fraction must be a number in [0, 1], got {g!r}")
        c = self.sigma_c
        if c is not None and (isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) or c <= 0):
            raise InputError(f"material {self.name!r}: sigma_c must be a finite number > 0 [Pa] or None, got {c!r}")

    @property
    def bilinear(self) -> bool:
        """True when tension and compression moduli differ (Table 1 rows A2, B2)."""
        return self.E_tension != self.E_compression

    @property
    def softening(self) -> bool:
        """True when the bonds need the softening law (a fracture energy or a compressive cap;
        laws.bond_law_for)."""
        return self.G_f1 > 0 or self.G_f2 > 0 or self.sigma_c is not None

    def with_(self, **changes) -> "Material":
        """A copy with some parameters changed (the dataclass stays immutable)."""
        return replace(self, **changes)


PARAMETER_FILE = package_dir("taichi_gcm.specimens") / "lac_du_bonnet.toml"
# parameter-file keys -> (Material field, factor to SI)
FILE_UNITS = {"E_tension_GPa": ("E_tension", 1e9), "E_compression_GPa": ("E_compression", 1e9),
              "eta": ("eta", 1.0), "sigma_t_MPa": ("sigma_t", 1e6), "tau_MPa": ("tau", 1e6), "mu": ("mu", 1.0),
              "density_kg_m3": ("density", 1.0), "G_f1_J_m2": ("G_f1", 1.0), "G_f2_J_m2": ("G_f2", 1.0),
              "slit_fraction": ("slit_fraction", 1.0), "sigma_c_MPa": ("sigma_c", 1e6),
              "slit_gapped_fraction": ("slit_gapped_fraction", 1.0)}


def _table1() -> dict:
    """Table 1 of the paper, with SPEC section 6's corrections (last row is B2; A3 = A1 with
    mu = 0), from the packaged parameter file (trusted: tests/test_specimen.py reads it
    through the validating reader too)."""
    doc = tomllib.loads(PARAMETER_FILE.read_text())
    return {name: Material(name=name, **{FILE_UNITS[k][0]: v * FILE_UNITS[k][1] for k, v in table.items()})
            for name, table in doc.items()}


PARAMETER_SETS = _table1()

# The assembly each set was calibrated on (paper Table 1 / SPEC section 6).
SET_ASSEMBLY = {"GCM-A1": "coarse", "GCM-A2": "coarse", "GCM-A3": "coarse",
                "GCM-B1": "fine", "GCM-B2": "fine", **{name: "coarse" for name in PARAMETER_SETS if name.startswith("GCM-S")}}


def parameter_set(name: str) -> Material:
    """The named Table 1 set; an unknown name is an InputError listing the known ones."""
    try:
        return PARAMETER_SETS[name]
    except KeyError:
        raise InputError(f"unknown parameter set {name!r}; known sets: {', '.join(PARAMETER_SETS)}") from None
