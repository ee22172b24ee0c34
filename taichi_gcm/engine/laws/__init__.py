"""Every force law of the engine, as pure ``ti.func``s, and the bond laws' host side: one
module per law family, re-exported here (``laws.point_law``, ``laws.GCM``, ``laws.wall_overlap``...).

The kernels (kernels.py, contacts.py) do kinematics, gathers and bookkeeping and call
these laws; they do not contain one. Each law has its equation here and its closed-form
test in tests/test_laws.py (each ``ti.func`` called through a tiny test kernel at
analytic points). Equation numbers are the paper's (Monteiro Azevedo & Lemos, 3D-GCM);
signs and units as SPEC §1: compression positive, SI.

* bond.py, the brittle bond point: ``point_law`` (Figure 2), the point's normal stiffness,
  ``Material -> constants`` (eq. 19-20, eq. 18 stiffness sums), closed forms;
* softening.py, the softening bond point (linear softening to the fracture energies, a
  point history, optional compressive cap) and its host side;
* registry.py, the ``BondLaw`` records (``GCM``, ``GCM_BILINEAR``, ..., ``SOFTENING_LAWS``),
  ``BOND_LAWS`` by name and ``bond_law_for(material)``, compiled in through
  ``Features.bond_law``;
* unbonded.py, unbonded contact: ``unbonded_stiffness`` (eq. 19 with ``d0 = R_A + R_B``;
  genesis' NumPy twin is packing.contact_stiffness, which says why) and ``unbonded_force``
  (no tension, Coulomb);
* wall.py: ``wall_overlap`` (with a bounded panel's edge bands, ``panel_weight``),
  ``wall_contact`` (``k_w = factor E_c pi R``, SPEC §5), and the energy a panel gives where
  its weight changes (``panel_edge_work``);
* motion.py: ``damped_increment`` (eqs. 1-3), ``scaled_mass`` (eq. 17-18 with the
  (1 + alpha) of docs/engine.md), ``servo_speed`` (the membrane and isotropic servo);
* frame.py, frame kinematics shared by bonds and contacts: ``rotate_frame``, ``rotate_vector``.

The modules import one way (bond <- softening <- registry); only registry.py imports both
bond modules, so no law module imports this package.
"""

from taichi_gcm.engine.laws.bond import (gcm_bilinear_point, gcm_bilinear_surface_point, gcm_closed_forms,
                                         gcm_constants, gcm_load, gcm_point, gcm_surface_load, gcm_surface_point,
                                         normal_stiffness_bilinear, normal_stiffness_linear, point_law,
                                         spring_energy)
from taichi_gcm.engine.laws.frame import rotate_frame, rotate_vector
from taichi_gcm.engine.laws.motion import damped_increment, damping_work, scaled_mass, servo_speed
from taichi_gcm.engine.laws.registry import (BOND_LAWS, CRACKED_CONTACTS, GCM, GCM_BILINEAR, GCM_BILINEAR_SURFACE,
                                             GCM_SURFACE, SOFTENING_LAWS, BondLaw, bond_law_for)
from taichi_gcm.engine.laws.softening import (damage_step, softening_closed_forms, softening_constants,
                                              softening_normal_force, softening_point_law)
from taichi_gcm.engine.laws.unbonded import unbonded_force, unbonded_stiffness
from taichi_gcm.engine.laws.wall import panel_edge_work, panel_weight, wall_contact, wall_overlap

__all__ = ["BOND_LAWS", "CRACKED_CONTACTS", "GCM", "GCM_BILINEAR", "GCM_BILINEAR_SURFACE", "GCM_SURFACE",
           "SOFTENING_LAWS", "BondLaw", "bond_law_for", "damage_step", "damped_increment", "damping_work",
           "gcm_bilinear_point", "gcm_bilinear_surface_point", "gcm_closed_forms", "gcm_constants", "gcm_load",
           "gcm_point", "gcm_surface_load", "gcm_surface_point", "normal_stiffness_bilinear",
           "normal_stiffness_linear", "panel_edge_work", "panel_weight", "point_law", "rotate_frame",
           "rotate_vector", "scaled_mass", "servo_speed", "softening_closed_forms", "softening_constants",
           "softening_normal_force", "softening_point_law", "spring_energy", "unbonded_force",
           "unbonded_stiffness", "wall_contact", "wall_overlap"]
