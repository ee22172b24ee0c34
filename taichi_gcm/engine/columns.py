"""The column constants of the packed arrays, one name per column (generated).

``<PREFIX>_<COLUMN>`` is the column's index in its array (the vec3 row of a vector
array), ``N_<ARRAY>`` the array's full width. Written by ``schema.columns_source``
from ``schema.ARRAYS``, the one declaration of the arrays: do not edit; change
ARRAYS and run ``python -m taichi_gcm.engine.schema``.
"""

# bond_ab (model, bond): the bonded pair (normal from A to B)
BA_A = 0  # [-] particle A
BA_B = 1  # [-] particle B
N_BOND_AB = 2

# bond_const (model, bond): bond-law constants (laws.BondLaw.constants)
BC_KN = 0  # [N/m] normal stiffness, compression (eq. 19)
BC_KN_T = 1  # [N/m] normal stiffness, tension (bilinear sets; = KN otherwise)
BC_KS = 2  # [N/m] shear stiffness eta Kn
BC_FNT = 3  # [N] tensile strength (eq. 20)
BC_FS = 4  # [N] shear strength (eq. 20)
BC_MU = 5  # [-] friction coefficient
BC_RB = 6  # [m] bond radius min(R_A, R_B)
BC_KT = 7  # [N/m] eq. 18 translational stiffness
BC_KTH_A = 8  # [N m] eq. 18 rotational stiffness, side A
BC_KTH_B = 9  # [N m] eq. 18 rotational stiffness, side B
BC_GAP = 10  # [m] initial surface gap max(d0 - R_A - R_B, 0) (only with surface_contact)
# [m] critical crack opening 2 G_f1 / sigma_t of the softening law (0: brittle in tension) (only with
# softening)
BC_WC1 = 11
BC_WC2 = 12  # [m] critical slip 2 G_f2 / tau of the softening law (0: brittle in shear) (only with softening)
# [N] compressive cap sigma_c pi Rb^2 of the friction term of the shear strength (only with compressive_cap)
BC_FNC = 13
N_BOND_CONST = 14

# layout (model, point): the local-point layout (layouts.py)
LY_S = 0  # [Rb] in-plane coordinate along s
LY_T = 1  # [Rb] along t
LY_W = 2  # [-] area weight
N_LAYOUT = 3

# particle_const (model, particle): per-particle constants
PC_R = 0  # [m] radius
PC_MASS = 1  # [kg] real mass (dynamic mode)
PC_INERTIA = 2  # [kg m2] moment of inertia (dynamic mode)
PC_KT_BONDS = 3  # [N/m] sum of the particle's bonds' eq. 18 k_t (CSR order, at finalize)
PC_KTH_BONDS = 4  # [N m] sum of its bonds' eq. 18 k_theta of its side
N_PARTICLE_CONST = 5

# wall_geom (model, wall): wall geometry
WG_N = 0  # [-] inward unit normal
WG_E1 = 1  # [-] panel axis e1
WG_E2 = 2  # [-] panel axis e2
N_WALL_GEOM = 3

# wall_const (model, wall): wall constants
WC_KMOD = 0  # [Pa] stiffness modulus factor E_c (k_w = KMOD pi r)
WC_HALF1 = 1  # [m] panel half extent along e1 (<= 0: unbounded)
WC_HALF2 = 2  # [m] panel half extent along e2
WC_VMAX = 3  # [m/step] servo travel limit
# [-] edge band along e1 where the panel's force ramps to 0 at its edge, a fraction of HALF1 (0: a hard
# edge)
WC_BAND1 = 4
WC_BAND2 = 5  # [-] edge band along e2, a fraction of HALF2
N_WALL_CONST = 6

# contact_const (model, scene): unbonded-contact constants
CC_E = 0  # [Pa] E_c of unbonded contacts
CC_ETA = 1  # [-] Ks / Kn
CC_MU = 2  # [-] friction
CC_SKIN = 3  # [m] neighbour-search skin
N_CONTACT_CONST = 4

# particle (state, particle): per-particle motion
P_X = 0  # [m] position
P_V = 1  # [m/s] velocity (half steps)
P_W = 2  # [rad/s] spin (half steps)
P_F = 3  # [N] contact force of the last step
P_M = 4  # [N m] contact moment of the last step
P_XREF = 5  # [m] position at the last neighbour rebuild (only with walls|contacts)
P_FEXT = 6  # [N] applied force (only with external)
# [J] energy: (damping work so far, kinetic energy now, friction work of its unbonded contacts so far) (only
# with energy)
P_E = 7
# [J] (energy stored at step 0 in its bonds (A side), contacts (i side) and walls, work done so far by what
# prescribes its motion, 0) (only with energy)
P_E0 = 8
# [J] (work done on it so far by bounded panels whose footprint switched a contact on or off, by the host's
# changes of the walls (Solver.set_wall_geometry); kinetic energy its scaled masses' changes gave it so far)
# (only with energy)
P_EW = 9
N_PARTICLE = 10

# bond_vec (state, bond): per-bond frame and resultant
B_N = 0  # [-] normal of the last step
B_S = 1  # [-] in-plane axis s (t = n x s)
B_F = 2  # [N] force on B
B_MA = 3  # [N m] moment on A about its centre
B_MB = 4  # [N m] moment on B about its centre
B_E = 5  # [J] energy so far: (released at cracking, friction work of cracked points, 0) (only with energy)
N_BOND_VEC = 6

# point_f (state, point): per-point forces
PT_U = 0  # [m] accumulated normal approach (compression > 0)
PT_FS = 1  # [N] shear force along s
PT_FT = 2  # [N] shear force along t
PT_D = 3  # [-] softening damage D in [0, 1] (1: cracked; read only in POINT_SOFTENING) (only with softening)
PT_WP = 4  # [m] plastic crack opening of the softening law (>= 0) (only with softening)
N_POINT_F = 5

# point_int (state, point): per-point crack state
PI_STATE = 0  # [-] POINT_INTACT / POINT_TENSION / POINT_SHEAR / POINT_SLIT / POINT_SOFTENING
PI_STEP = 1  # [step] step of the crack (-1 intact)
N_POINT_INT = 2

# wall (state, wall): wall motion
W_X = 0  # [m] position
W_V = 1  # [m/s] velocity
W_XREF = 2  # [m] position at the last rebuild
N_WALL = 3

# wall_load (state, wall): wall reactions and servo
WL_FORCE = 0  # [N] normal force of the particles on the wall
WL_KSUM = 1  # [N/m] summed contact stiffness
WL_TARGET = 2  # [N] servo target force
WL_GAIN = 3  # [-] servo gain (0: not servo-driven)
WL_PARTIAL = 4  # [N, N/m] (force, stiffness) of 64 fixed chunks of the wall's list
WL_WORK = 132  # [J] work done by the wall on the particles so far (only with energy)
N_WALL_LOAD = 133

# flags (state, scene): counters and flags
FL_LOG_COUNT = 0  # [-] crack-log rows used
FL_LOG_OVERFLOW = 1  # [-] a crack found no row
FL_TENSION = 2  # [-] tension cracks
FL_SHEAR = 3  # [-] shear cracks
FL_BLOW_STEP = 4  # [-] step of a blow-up
FL_BLOW_PARTICLE = 5  # [-] its particle
FL_BLOW_KIND = 6  # [-] BLOW_*
FL_FROZEN = 7  # [-] state frozen
FL_N_CONTACTS = 8  # [-] live candidate pairs
FL_REBUILD = 9  # [-] a rebuild is due
FL_OVERRUN = 10  # [-] a particle moved more than the skin
FL_CONTACT_OVERFLOW = 11  # [-] candidate list over capacity
N_FLAGS = 12

# log (state, crack): crack log (grows at a sync)
LG_BOND = 0  # [-] bond
LG_POINT = 1  # [-] point
LG_MODE = 2  # [-] POINT_TENSION / POINT_SHEAR
LG_STEP = 3  # [step] step
LG_X = 4  # [m] position x
LG_Y = 5  # [m] y
LG_Z = 6  # [m] z
LG_NX = 7  # [-] normal x
LG_NY = 8  # [-] y
LG_NZ = 9  # [-] z
N_LOG = 10

# contact_pair (state, contact): unbonded candidate pairs
CP_I = 0  # [-] particle i
CP_J = 1  # [-] particle j > i
N_CONTACT_PAIR = 2

# contact_vec (state, contact): unbonded contacts
CV_N = 0  # [-] normal of the last step (0: not touching)
CV_FS = 1  # [N] shear force (global)
CV_F = 2  # [N] force on j
CV_MI = 3  # [N m] moment on i
CV_MJ = 4  # [N m] moment on j
CV_K = 5  # [N/m, N m] (k_t, k_theta_i, k_theta_j) of the mass scaling
CV_E = 6  # [J] (friction work of the last step, 0, 0) (only with energy)
N_CONTACT_VEC = 7
