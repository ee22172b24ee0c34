"""The bond laws as records (``BondLaw``): the brittle GCM laws (one modulus or bilinear,
cracked points pushing on the bond's reference or on the surfaces) and the softening laws,
their registry by name (``BOND_LAWS``) and the choice for a material (``bond_law_for``).
The law modules (bond.py, softening.py) hold the ``ti.func``s and host functions the
records name; this module is the only one that imports both."""
from dataclasses import dataclass
from typing import Callable

import taichi as ti

from taichi_gcm.engine import schema
from taichi_gcm.engine.fields import f64, vec2
from taichi_gcm.engine.laws.bond import (gcm_bilinear_point, gcm_bilinear_surface_point, gcm_closed_forms,
                                         gcm_constants, gcm_load, gcm_point, gcm_surface_load, gcm_surface_point,
                                         normal_stiffness_bilinear, normal_stiffness_linear)
from taichi_gcm.engine.laws.softening import (_softening_load, _softening_point, softening_closed_forms,
                                              softening_constants)


@dataclass(frozen=True)
class BondLaw:
    """A bond law as a record (YADE's Ip2 + Law2 in one): its name, the bond_const columns
    it fills (schema.py), its ``Material -> constants`` map (including the eq. 18
    stiffness sums the mass scaling reads), and two ``ti.func``s the bond kernel calls
    through ``Features.bond_law``: ``load(bond_const, e)`` (its constants of bond e, once
    per bond) and ``point(c, w, U, fs_old, vs, vt, dt, state) -> (Fn, Fs, state,
    cracked_now, energy)`` (energy: vec3 released, slipped, stored [J]) for a local point of weight ``w``, accumulated approach ``U`` [m],
    stored shear force ``fs_old`` [N] and shear velocity ``(vs, vt)`` in the bond frame;
    and its closed forms. Adding a law: its ``ti.func``s in a law module, a record here
    (and its columns in schema.py if it needs others), plus its tests. ``cracked_contact``
    says where its cracked points push again (``CRACKED_CONTACTS``, SPEC §2).

    ``history``: the law carries a per-point history, point_f ``(PT_D, PT_WP)`` (allocated only
    where ``Features.softening``): its ``point`` then takes it as a ninth argument ``h`` (vec2;
    zeros unless the point is POINT_SOFTENING, the only state whose history the callers read)
    and the approach before the step ``U_before`` as a tenth (its energy terms' midpoint), then
    ``bond_const, e`` (the constants it needs only where a point yields, read there), and
    returns ``h`` updated as a sixth result, ``(Fn, Fs, state, cracked_now, energy, h)``;
    the callers (bonds.bond_point, energy's stored-energy kernel) choose the call form under
    ``ti.static``, so the laws without history compile as before."""

    name: str
    columns: tuple
    constants: Callable
    load: Callable
    point: Callable
    closed_forms: Callable
    cracked_contact: str = "bond"
    history: bool = False


CRACKED_CONTACTS = schema.CRACKED_CONTACTS
_GCM_COLUMNS = tuple(c.name for c in schema.BY_NAME["bond_const"].columns)
GCM = BondLaw("gcm", _GCM_COLUMNS, gcm_constants, gcm_load, gcm_point, gcm_closed_forms)
GCM_BILINEAR = BondLaw("gcm-bilinear", _GCM_COLUMNS, gcm_constants, gcm_load, gcm_bilinear_point, gcm_closed_forms)
GCM_SURFACE = BondLaw("gcm-surface", _GCM_COLUMNS, gcm_constants, gcm_surface_load, gcm_surface_point,
                      gcm_closed_forms, cracked_contact="surface")
GCM_BILINEAR_SURFACE = BondLaw("gcm-bilinear-surface", _GCM_COLUMNS, gcm_constants, gcm_surface_load,
                               gcm_bilinear_surface_point, gcm_closed_forms, cracked_contact="surface")


def _softening_law(bilinear: bool, surface: bool, cap: bool) -> BondLaw:
    stiffness = normal_stiffness_bilinear if bilinear else normal_stiffness_linear

    @ti.func
    def load(bond_const: ti.template(), e):
        return _softening_load(bond_const, e, surface, cap)

    @ti.func
    def point(c, w: f64, U: f64, fs_old: vec2, vs: f64, vt: f64, dt: f64, state: ti.i32, h: vec2, U_before: f64,
              bond_const: ti.template(), e):
        return _softening_point(c, w, U, fs_old, vs, vt, dt, state, h, U_before, bond_const, e, stiffness,
                                surface, cap)

    name = "gcm-softening" + "-bilinear" * bilinear + "-surface" * surface + "-cap" * cap
    return BondLaw(name, _GCM_COLUMNS, softening_constants, load, point, softening_closed_forms,
                   cracked_contact="surface" if surface else "bond", history=True)


# (bilinear, surface, cap) -> record
SOFTENING_LAWS = {(b, s, c): _softening_law(b, s, c) for b in (False, True) for s in (False, True) for c in (False, True)}
BOND_LAWS = {law.name: law for law in (GCM, GCM_BILINEAR, GCM_SURFACE, GCM_BILINEAR_SURFACE,
                                       *SOFTENING_LAWS.values())}


def bond_law_for(material, cracked_contact: str = "bond") -> BondLaw:
    """The law of a material: bilinear when its tension and compression moduli differ;
    the softening law where it has a fracture energy or a compressive cap
    (``Material.softening``: G_f1 = G_f2 = 0 without a cap is the brittle law, bit for bit);
    ``cracked_contact`` one of CRACKED_CONTACTS."""
    if cracked_contact not in CRACKED_CONTACTS:
        raise ValueError(f"cracked_contact must be one of {', '.join(CRACKED_CONTACTS)}, got {cracked_contact!r}")
    bilinear = material is not None and material.bilinear
    if material is not None and material.softening:
        return SOFTENING_LAWS[(bilinear, cracked_contact == "surface", material.sigma_c is not None)]
    if cracked_contact == "surface":
        return GCM_BILINEAR_SURFACE if bilinear else GCM_SURFACE
    return GCM_BILINEAR if bilinear else GCM
