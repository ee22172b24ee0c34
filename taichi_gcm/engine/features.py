"""The compiled features of a scene: one frozen record.

``Features`` is what the step kernel is specialised on (``ti.template()``: a change
recompiles, a scene that does not use a feature has it compiled out), what a checkpoint's
Model digest records and what result.json lists as ``compiled_features``. The Model holds
the scene's part (``Model.features``); the Solver adds its own choices (``serial``,
``parallel_walls``). Column flags of schema.py name these fields.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

from taichi_gcm.engine.laws import GCM, BondLaw


@dataclass(frozen=True)
class Features:
    """n_points : local points per bond (the point loop is unrolled up to 8)
    bond_law     : the bond's law (laws.BondLaw; ``gcm-bilinear`` for two moduli, ``-surface``
                   where cracked points push once the surfaces touch, ``gcm-softening...`` the
                   softening law with its point history, ``-cap`` its compressive cap)
    quasi_static : scaled masses (eq. 17-18) instead of real ones
    bonds, walls, external, servo, contacts : the scene has bonds / walls / applied forces /
                   servo-driven walls / unbonded contacts
    energy       : the energy budget's accumulators (damping, friction and boundary work,
                   energy released at cracking; engine/energy.py)
    serial       : every loop on one thread (small scenes; the Solver's choice)
    parallel_walls : wall reactions in fixed parallel chunks (GPU; the Solver's choice)"""

    n_points: int = 1
    bond_law: BondLaw = GCM
    quasi_static: bool = True
    bonds: bool = False
    walls: bool = False
    external: bool = False
    servo: bool = False
    contacts: bool = False
    energy: bool = False
    serial: bool = False
    parallel_walls: bool = False

    def __post_init__(self):
        # the kernel looks its template arguments up by hash at every launch: hash once
        object.__setattr__(self, "_hash", hash(tuple(getattr(self, f.name) for f in fields(self))))

    def __hash__(self) -> int:
        return self._hash

    @property
    def bilinear(self) -> bool:
        return "bilinear" in self.bond_law.name.split("-")

    @property
    def surface_contact(self) -> bool:
        """Cracked points of gapped pairs push once the surfaces touch (laws.CRACKED_CONTACTS)."""
        return self.bond_law.cracked_contact == "surface"

    @property
    def softening(self) -> bool:
        """The bond law carries a point history (point_f PT_D, PT_WP; laws.BondLaw.history)."""
        return self.bond_law.history

    @property
    def compressive_cap(self) -> bool:
        """The friction term of the intact points' shear strength is capped (bond_const BC_FNC)."""
        return "cap" in self.bond_law.name.split("-")

    def as_dict(self) -> dict:
        """JSON-able: the law by name."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["bond_law"] = self.bond_law.name
        return out


