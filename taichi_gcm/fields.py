"""Layouts of the packed Taichi arrays shared by the kernels (columns and rows).

Arrays are packed so a step kernel takes few arguments: each ``ti.ndarray`` argument
costs about 9 us of launch time on this machine.

Storage. Every array starts as a ``ti.ndarray`` (one compiled kernel serves every scene).
The fixed-shape arrays the step reads and writes most (``HOT_MODEL``, ``HOT_STATE``) can
instead live in Taichi fields (``Solver(storage="fields")``, the default for large
scenes): a field's shape and address are compile-time constants, so each access is a
constant offset instead of a reload of the array's pointer and strides, which made the
whole step x1.3-1.4 faster on the CPU (docs/performance.md, optimisation 4), at the price
of compiling the kernels for each scene. The kernels are built once per storage from
one body (``kernels.make_advance``, ``contacts.make_build_contacts``): ``ND_HOT`` and
``FIELD_HOT`` hold the annotations of the hot arguments.
"""
from types import SimpleNamespace

import taichi as ti

f64 = ti.f64
vec3 = ti.types.vector(3, f64)
vec2 = ti.types.vector(2, f64)
vec6 = ti.types.vector(6, f64)

NO_STEP = 2 ** 31 - 1

# Packed arrays (fewer kernel arguments: each costs ~9 us of launch time here).
# particle (N,5..7) vec3 rows: position, velocity, spin, contact force, contact moment,
# then the optional rows, allocated only when a scene uses them (State.initial):
# position at the last neighbour-search rebuild (walls or unbonded contacts) and the
# applied external force (external_forces=True; the row before it is then allocated too)
P_X, P_V, P_W, P_F, P_M, P_XREF, P_FEXT = range(7)
N_PARTICLE_ROWS = 7
# contact_vec (C,6) vec3 rows of unbonded contacts: normal of the last step (zero: not
# touching), shear force [N] (global), force on j, moment on i, moment on j, and
# (k_t, k_theta_i, k_theta_j) of the mass scaling (zero when not touching)
CV_N, CV_FS, CV_F, CV_MI, CV_MJ, CV_K = range(6)
# contact_const: E_c [Pa], eta, mu, skin [m] of unbonded contacts
CC_E, CC_ETA, CC_MU, CC_SKIN = range(4)
# particle_const (N,5) columns: radius [m], real mass [kg], moment of inertia [kg m2], and
# the sums over the particle's bonds of their eq. 18 stiffnesses k_t [N/m] and k_theta
# [N m] (constant; summed at finalize in CSR order; contacts and walls are added per step)
PC_R, PC_MASS, PC_INERTIA, PC_KT_BONDS, PC_KTH_BONDS = range(5)
# bond_vec (M,5) vec3 rows: normal, in-plane axis s, force on B, moment on A, moment on B
B_N, B_S, B_F, B_MA, B_MB = range(5)
# point_f (M,P,3) columns: U [m], shear force along s and t [N]
PT_U, PT_FS, PT_FT = range(3)
# point_int (M,P,2) columns: state (POINT_*), step of the crack (-1 intact)
PI_STATE, PI_STEP = range(2)
# wall_geom (W,3) vec3 rows: inward normal, panel axes e1, e2;  wall (W,2) vec3: x, v
WG_N, WG_E1, WG_E2 = range(3)
W_X, W_V, W_XREF = range(3)        # position, velocity, position at the last rebuild
# wall_lists (W+1 + L + N+1 + L,) i32: wall->particle candidate offsets and particle
# ids, then particle->wall offsets and wall ids (L candidate pairs; built at rebuilds)
# log (C, 10) columns: bond, point, mode, step, x, y, z, nx, ny, nz
LOG_COLS = 10

# layouts with more points than this run a loop instead of unrolled code (compile time)
UNROLL_POINTS = 8

# bond_const columns (per bond, SI units)
BC_KN, BC_KN_T, BC_KS, BC_FNT, BC_FS, BC_MU, BC_RB, BC_KT, BC_KTH_A, BC_KTH_B = range(10)
N_BOND_CONST = 10

# flags columns (int32)
FL_LOG_COUNT, FL_LOG_OVERFLOW, FL_TENSION, FL_SHEAR, FL_BLOW_STEP, FL_BLOW_PARTICLE, \
    FL_BLOW_KIND, FL_FROZEN, FL_N_CONTACTS, FL_REBUILD, FL_OVERRUN, FL_CONTACT_OVERFLOW = range(12)
N_FLAGS = 12
# blow-up kinds: NaN/Inf; runaway motion; a bond whose normal turned by more than 60 deg
# in one step (centres pushed through each other); a quasi-static particle with an
# applied force and nothing to resist it
BLOW_NAN, BLOW_RUNAWAY, BLOW_BOND, BLOW_UNRESISTED = 1, 2, 3, 4
BOND_TURN_COS = 0.5

# point_state values
POINT_INTACT, POINT_TENSION, POINT_SHEAR = 0, 1, 2

# wall_const columns: stiffness modulus factor*E_c [Pa], half extents of the panel
# along wall_e1 / wall_e2 [m] (<= 0 means unbounded), servo travel limit [m per step]
WC_KMOD, WC_HALF1, WC_HALF2, WC_VMAX = range(4)
N_WALL_CONST = 4
# wall_load (W,4) columns: normal force of the particles on the wall [N], summed contact
# stiffness [N/m] (both outputs), servo target force [N] and gain (0 = not servo-driven)
WL_FORCE, WL_KSUM, WL_TARGET, WL_GAIN = range(4)
# then WALL_CHUNKS (force, stiffness) pairs: partial sums of fixed chunks of each wall's
# candidate list (the parallel deterministic wall reaction, kernels.integrate_phase)
WL_PARTIAL = 4
WALL_CHUNKS = 64
N_WALL_LOAD = WL_PARTIAL + 2 * WALL_CHUNKS

nd_f = ti.types.ndarray(dtype=f64, ndim=1)
nd_f2 = ti.types.ndarray(dtype=f64, ndim=2)
nd_f3 = ti.types.ndarray(dtype=f64, ndim=3)
nd_i = ti.types.ndarray(dtype=ti.i32, ndim=1)
nd_i2 = ti.types.ndarray(dtype=ti.i32, ndim=2)
nd_i3 = ti.types.ndarray(dtype=ti.i32, ndim=3)
nd_v3_2 = ti.types.ndarray(dtype=vec3, ndim=2)

# storage of the hot arrays: the annotations of their kernel arguments
HOT_MODEL = ("bond_ab", "bond_const", "layout", "particle_const", "particle_kind", "csr")
HOT_STATE = ("particle", "bond_vec", "point_f", "point_int")
ND_HOT = SimpleNamespace(f2=nd_f2, f3=nd_f3, i=nd_i, i2=nd_i2, i3=nd_i3, v3_2=nd_v3_2)
FIELD_HOT = SimpleNamespace(**{k: ti.template() for k in vars(ND_HOT)})
STORAGES = {"ndarray": ND_HOT, "fields": FIELD_HOT}
