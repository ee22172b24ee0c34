"""The packed arrays of a scene, declared once: entity, columns, units, dtype, feature.

Arrays are packed so the step kernel takes few arguments (each ``ti.ndarray`` argument
costs ~9 us of launch time on this machine). Everything else is derived from ``ARRAYS``:

* the column constants (``BC_KN``, ``P_X``, ``N_BOND_CONST`` ...) read by the kernels at
  compile time (``PREFIX_COLUMN`` = its index, ``N_<NAME>`` = the width): written out as
  plain names in columns.py by ``columns_source`` (``python -m taichi_gcm.engine.schema``
  regenerates it; tests/test_schema.py checks the committed file is current);
* allocation (``host_zeros``: shape and dtype for the scene's sizes and Features);
* which arrays live in Taichi fields for ``storage="fields"`` (``HOT_MODEL``, ``HOT_STATE``;
  fields.py holds the kernel annotations of both storages, AoS and SoA alike: a field has
  the ndarray's shape and element type, only its memory order differs);
* the memory report (``nbytes``; memory.declared_layout, equal to the measured one);
* the checkpoint layout (``vector_width``: which trailing axis is a Taichi vector);
* the table in docs/engine.md (``markdown_table``; tests/test_schema.py keeps it current).

Sizes: N particles, M bonds, P local points per bond, W walls (M, W at least 1: a scene
without bonds or walls gets one-row placeholders), L crack-log rows, C unbonded-contact
capacity, Q wall-list capacity. This module imports nothing of the engine (the data
modules read it; the kernels read it and columns.py; neither reads the other).
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

NO_STEP = 2 ** 31 - 1


@dataclass(frozen=True)
class Column:
    """One column (scalar arrays) or vec3 row (vector arrays) of a packed array."""

    name: str                    # constant suffix: BC_ + KN
    unit: str
    doc: str
    feature: str | None = None   # allocated only when this Features flag is on ("a|b": either)
    width: int = 1               # a block of columns (wall_load's partial sums)


@dataclass(frozen=True)
class Array:
    """A packed array: name, owner (model / state), shape over the sizes, element dtype,
    vector width (3: vec3 elements, 0: scalars), the prefix of its column constants."""

    name: str
    owner: str
    entity: str
    shape: tuple                 # expressions over N, M, P, W, L, C, Q, COLS
    dtype: str                   # "f64" or "i32"
    vec: int
    prefix: str | None
    columns: tuple
    doc: str
    hot: bool = False            # in Taichi fields with storage="fields"

    @property
    def width(self) -> int:
        return sum(c.width for c in self.columns)


C = Column
ARRAYS = (
    # ------------------------------------------------------------------ model (constant)
    Array("bond_ab", "model", "bond", ("M", "COLS"), "i32", 0, "BA", (C("A", "-", "particle A"),
                                                                       C("B", "-", "particle B")),
          "the bonded pair (normal from A to B)", hot=True),
    Array("bond_const", "model", "bond", ("M", "COLS"), "f64", 0, "BC", (
        C("KN", "N/m", "normal stiffness, compression (eq. 19)"),
        C("KN_T", "N/m", "normal stiffness, tension (bilinear sets; = KN otherwise)"),
        C("KS", "N/m", "shear stiffness eta Kn"), C("FNT", "N", "tensile strength (eq. 20)"),
        C("FS", "N", "shear strength (eq. 20)"), C("MU", "-", "friction coefficient"),
        C("RB", "m", "bond radius min(R_A, R_B)"), C("KT", "N/m", "eq. 18 translational stiffness"),
        C("KTH_A", "N m", "eq. 18 rotational stiffness, side A"),
        C("KTH_B", "N m", "eq. 18 rotational stiffness, side B"),
        C("GAP", "m", "initial surface gap max(d0 - R_A - R_B, 0)", feature="surface_contact"),
        C("WC1", "m", "critical crack opening 2 G_f1 / sigma_t of the softening law (0: brittle in tension)",
          feature="softening"),
        C("WC2", "m", "critical slip 2 G_f2 / tau of the softening law (0: brittle in shear)", feature="softening"),
        C("FNC", "N", "compressive cap sigma_c pi Rb^2 of the friction term of the shear strength",
          feature="compressive_cap")),
          "bond-law constants (laws.BondLaw.constants)", hot=True),
    Array("layout", "model", "point", ("P", "COLS"), "f64", 0, "LY", (
        C("S", "Rb", "in-plane coordinate along s"), C("T", "Rb", "along t"), C("W", "-", "area weight")),
          "the local-point layout (layouts.py)", hot=True),
    Array("particle_const", "model", "particle", ("N", "COLS"), "f64", 0, "PC", (
        C("R", "m", "radius"), C("MASS", "kg", "real mass (dynamic mode)"),
        C("INERTIA", "kg m2", "moment of inertia (dynamic mode)"),
        C("KT_BONDS", "N/m", "sum of the particle's bonds' eq. 18 k_t (CSR order, at finalize)"),
        C("KTH_BONDS", "N m", "sum of its bonds' eq. 18 k_theta of its side")), "per-particle constants", hot=True),
    Array("particle_kind", "model", "particle", ("N",), "i32", 0, None, (),
          "0 free, 1 prescribed velocity", hot=True),
    Array("csr", "model", "particle", ("N+1+2*M",), "i32", 0, None, (),
          "each particle's bonds: N+1 offsets, then codes 2*bond + side (1: the bond's B)", hot=True),
    Array("wall_geom", "model", "wall", ("W", "COLS"), "f64", 3, "WG", (
        C("N", "-", "inward unit normal"), C("E1", "-", "panel axis e1"), C("E2", "-", "panel axis e2")),
          "wall geometry"),
    Array("wall_const", "model", "wall", ("W", "COLS"), "f64", 0, "WC", (
        C("KMOD", "Pa", "stiffness modulus factor E_c (k_w = KMOD pi r)"),
        C("HALF1", "m", "panel half extent along e1 (<= 0: unbounded)"),
        C("HALF2", "m", "panel half extent along e2"), C("VMAX", "m/step", "servo travel limit"),
        C("BAND1", "-", "edge band along e1 where the panel's force ramps to 0 at its edge, a fraction of "
          "HALF1 (0: a hard edge)"), C("BAND2", "-", "edge band along e2, a fraction of HALF2")),
          "wall constants"),
    Array("contact_const", "model", "scene", ("COLS",), "f64", 0, "CC", (
        C("E", "Pa", "E_c of unbonded contacts"), C("ETA", "-", "Ks / Kn"), C("MU", "-", "friction"),
        C("SKIN", "m", "neighbour-search skin")), "unbonded-contact constants"),
    # ------------------------------------------------------------------ state (per step)
    Array("particle", "state", "particle", ("N", "COLS"), "f64", 3, "P", (
        C("X", "m", "position"), C("V", "m/s", "velocity (half steps)"), C("W", "rad/s", "spin (half steps)"),
        C("F", "N", "contact force of the last step"), C("M", "N m", "contact moment of the last step"),
        C("XREF", "m", "position at the last neighbour rebuild", feature="walls|contacts"),
        C("FEXT", "N", "applied force", feature="external"),
        C("E", "J", "energy: (damping work so far, kinetic energy now, friction work of its unbonded "
          "contacts so far)", feature="energy"),
        C("E0", "J", "(energy stored at step 0 in its bonds (A side), contacts (i side) and walls, work "
          "done so far by what prescribes its motion, 0)", feature="energy"),
        C("EW", "J", "(work done on it so far by bounded panels whose footprint switched a contact on or "
          "off, by the host's changes of the walls (Solver.set_wall_geometry); kinetic energy its scaled "
          "masses' changes gave it so far)", feature="energy")),
          "per-particle motion", hot=True),
    Array("bond_vec", "state", "bond", ("M", "COLS"), "f64", 3, "B", (
        C("N", "-", "normal of the last step"), C("S", "-", "in-plane axis s (t = n x s)"),
        C("F", "N", "force on B"), C("MA", "N m", "moment on A about its centre"),
        C("MB", "N m", "moment on B about its centre"),
        C("E", "J", "energy so far: (released at cracking, friction work of cracked points, 0)",
          feature="energy")), "per-bond frame and resultant", hot=True),
    Array("point_f", "state", "point", ("M", "P", "COLS"), "f64", 0, "PT", (
        C("U", "m", "accumulated normal approach (compression > 0)"), C("FS", "N", "shear force along s"),
        C("FT", "N", "shear force along t"),
        C("D", "-", "softening damage D in [0, 1] (1: cracked; read only in POINT_SOFTENING)", feature="softening"),
        C("WP", "m", "plastic crack opening of the softening law (>= 0)", feature="softening")),
          "per-point forces", hot=True),
    Array("point_int", "state", "point", ("M", "P", "COLS"), "i32", 0, "PI", (
        C("STATE", "-", "POINT_INTACT / POINT_TENSION / POINT_SHEAR / POINT_SLIT / POINT_SOFTENING"),
        C("STEP", "step", "step of the crack (-1 intact)")), "per-point crack state", hot=True),
    Array("wall", "state", "wall", ("W", "COLS"), "f64", 3, "W", (
        C("X", "m", "position"), C("V", "m/s", "velocity"), C("XREF", "m", "position at the last rebuild")),
          "wall motion"),
    Array("wall_load", "state", "wall", ("W", "COLS"), "f64", 0, "WL", (
        C("FORCE", "N", "normal force of the particles on the wall"),
        C("KSUM", "N/m", "summed contact stiffness"), C("TARGET", "N", "servo target force"),
        C("GAIN", "-", "servo gain (0: not servo-driven)"),
        C("PARTIAL", "N, N/m", "(force, stiffness) of 64 fixed chunks of the wall's list", width=128),
        C("WORK", "J", "work done by the wall on the particles so far", feature="energy")),
          "wall reactions and servo"),
    Array("flags", "state", "scene", ("COLS",), "i32", 0, "FL", tuple(C(n, "-", d) for n, d in (
        ("LOG_COUNT", "crack-log rows used"), ("LOG_OVERFLOW", "a crack found no row"),
        ("TENSION", "tension cracks"), ("SHEAR", "shear cracks"), ("BLOW_STEP", "step of a blow-up"),
        ("BLOW_PARTICLE", "its particle"), ("BLOW_KIND", "BLOW_*"), ("FROZEN", "state frozen"),
        ("N_CONTACTS", "live candidate pairs"), ("REBUILD", "a rebuild is due"),
        ("OVERRUN", "a particle moved more than the skin"),
        ("CONTACT_OVERFLOW", "candidate list over capacity"))), "counters and flags"),
    Array("log", "state", "crack", ("L", "COLS"), "f64", 0, "LG", tuple(C(n, u, d) for n, u, d in (
        ("BOND", "-", "bond"), ("POINT", "-", "point"), ("MODE", "-", "POINT_TENSION / POINT_SHEAR"),
        ("STEP", "step", "step"), ("X", "m", "position x"), ("Y", "m", "y"), ("Z", "m", "z"),
        ("NX", "-", "normal x"), ("NY", "-", "y"), ("NZ", "-", "z"))), "crack log (grows at a sync)"),
    Array("contact_pair", "state", "contact", ("C", "COLS"), "i32", 0, "CP", (
        C("I", "-", "particle i"), C("J", "-", "particle j > i")), "unbonded candidate pairs"),
    Array("contact_vec", "state", "contact", ("C", "COLS"), "f64", 3, "CV", (
        C("N", "-", "normal of the last step (0: not touching)"), C("FS", "N", "shear force (global)"),
        C("F", "N", "force on j"), C("MI", "N m", "moment on i"), C("MJ", "N m", "moment on j"),
        C("K", "N/m, N m", "(k_t, k_theta_i, k_theta_j) of the mass scaling"),
        C("E", "J", "(friction work of the last step, 0, 0)", feature="energy")), "unbonded contacts"),
    Array("contact_start", "state", "particle", ("N+1",), "i32", 0, None, (),
          "offsets of each particle's pairs (i side)"),
    Array("contact_csr", "state", "particle", ("N+1+2*C",), "i32", 0, None, (),
          "each particle's contacts: offsets, then codes 2*pair + side"),
    Array("wall_lists", "state", "wall", ("W+1+Q+N+1+Q",), "i32", 0, None, (),
          "wall -> particle offsets and ids, then particle -> wall offsets and ids"),
)
del C
BY_NAME = {a.name: a for a in ARRAYS}

# codes stored in the arrays
POINT_INTACT, POINT_TENSION, POINT_SHEAR = 0, 1, 2
# a point unbonded from the start (partial bonding, Material.slit_fraction): the point law treats
# it as cracked (compression and friction only), but it never cracks, so it is never counted
# or logged as a crack (crack counts come from state transitions, bonds.bond_point)
POINT_SLIT = 3
# a point of the softening law past its strength, not yet cracked (0 < D < 1): the only state
# whose history (point_f PT_D, PT_WP) is read; a POINT_INTACT point has D = 0 and w_p = 0
POINT_SOFTENING = 4
POINT_CRACKED = (POINT_TENSION, POINT_SHEAR)     # the states that are cracks
# where a cracked point of a gapped pair pushes again (SPEC §2; laws.BondLaw.cracked_contact):
# "bond", on the bond's reference U = 0 (lattice-style closure through the cement); "surface",
# once the particle surfaces touch (U > BC_GAP; overlapping pairs keep their reference)
CRACKED_CONTACTS = ("bond", "surface")
# the lab tests' default, chosen on the paper's specimens (docs/table2.md, "Where a cracked point
# pushes again"); the engine's ModelBuilder.add_bonds keeps the paper's literal "bond" unless told
DEFAULT_CRACKED_CONTACT = "surface"
# order of each particle's unbonded-contact candidates (contacts.py): by partner "index"
# (a run's bits independent of the search grid, the skin and the rebuild times), or the
# "grid" scan order of the earlier runs (their bits)
CONTACT_ORDERS = ("index", "grid")
DEFAULT_CONTACT_ORDER = "index"
# blow-up kinds: NaN/Inf; runaway motion; a bond whose normal turned by more than 60 deg
# in one step (centres pushed through each other); a quasi-static particle with an
# applied force and nothing to resist it
BLOW_NAN, BLOW_RUNAWAY, BLOW_BOND, BLOW_UNRESISTED = 1, 2, 3, 4
WALL_CHUNKS = 64                 # chunks of a wall's list summed in parallel (wall_load PARTIAL)


def column_constants() -> dict:
    """Every column constant by name: ``<PREFIX>_<COLUMN>`` its column (or vec3 row) index,
    ``N_<ARRAY>`` the array's full width (optional columns included), in declaration order."""
    out = {}
    for a in ARRAYS:
        if a.prefix is None:
            continue
        at = 0
        for c in a.columns:
            out[f"{a.prefix}_{c.name}"] = at
            at += c.width
        out[f"N_{a.name.upper()}"] = at
    return out


COLUMNS_PATH = Path(__file__).with_name("columns.py")


def columns_source() -> str:
    """The text of columns.py: the column constants as plain module names, one block per
    packed array, each with its column's unit and meaning (what an editor or grep finds)."""
    lines = ['"""The column constants of the packed arrays, one name per column (generated).',
             "",
             "``<PREFIX>_<COLUMN>`` is the column's index in its array (the vec3 row of a vector",
             "array), ``N_<ARRAY>`` the array's full width. Written by ``schema.columns_source``",
             "from ``schema.ARRAYS``, the one declaration of the arrays: do not edit; change",
             "ARRAYS and run ``python -m taichi_gcm.engine.schema``.",
             '"""']
    for a in ARRAYS:
        if a.prefix is None:
            continue
        lines += ["", f"# {a.name} ({a.owner}, {a.entity}): {a.doc}"]
        at = 0
        for c in a.columns:
            note = f"[{c.unit}] {c.doc}" + (f" (only with {c.feature})" if c.feature else "")
            line = f"{a.prefix}_{c.name} = {at}"
            if len(line) + 4 + len(note) <= 110:
                lines.append(f"{line}  # {note}")
            else:                                   # a long meaning: its comment above, wrapped
                lines += ["# " + part for part in textwrap.wrap(note, 106)] + [line]
            at += c.width
        lines.append(f"N_{a.name.upper()} = {at}")
    return "\n".join(lines) + "\n"


def write_columns() -> None:
    """Regenerate columns.py from ARRAYS."""
    COLUMNS_PATH.write_text(columns_source())


assert 2 * WALL_CHUNKS == BY_NAME["wall_load"].columns[-2].width
LOG_COLS = column_constants()["N_LOG"]
N_PARTICLE_ROWS = column_constants()["N_PARTICLE"]
HOT_MODEL = tuple(a.name for a in ARRAYS if a.hot and a.owner == "model")
HOT_STATE = tuple(a.name for a in ARRAYS if a.hot and a.owner == "state")


def enabled(feature: str | None, features) -> bool:
    """Whether a column's ``feature`` ("a|b": any of them) is on in ``features``."""
    return feature is None or any(bool(getattr(features, f)) for f in feature.split("|"))


def columns_used(name: str, features) -> int:
    """Columns (rows) allocated: up to the last enabled one (optional ones are last)."""
    used = 0
    for i, c in enumerate(BY_NAME[name].columns):
        if enabled(c.feature, features):
            used = i + 1
    return sum(c.width for c in BY_NAME[name].columns[:used])


def shape(name: str, sizes: dict, features=None) -> tuple:
    """The element shape of array ``name`` for ``sizes`` (N, M, P, W, L, C, Q)."""
    a = BY_NAME[name]
    env = dict(sizes, COLS=columns_used(name, features) if features is not None else a.width)
    return tuple(int(eval(e, {"__builtins__": {}}, env)) for e in a.shape)


def host_zeros(name: str, sizes: dict, features=None):
    """A zero NumPy array of ``name``'s full shape (elements' vector axis last)."""
    a = BY_NAME[name]
    return np.zeros(shape(name, sizes, features) + ((a.vec,) if a.vec else ()),
                    np.float64 if a.dtype == "f64" else np.int32)


def vector_width(name: str) -> int:
    """Components of a vector element of array ``name`` (0: scalars)."""
    return BY_NAME[name].vec


def nbytes(name: str, sizes: dict, features=None) -> int:
    """Bytes of array ``name`` for ``sizes`` (and the optional columns of ``features``)."""
    a = BY_NAME[name]
    count = 1
    for n in shape(name, sizes, features):
        count *= n
    return count * max(a.vec, 1) * (8 if a.dtype == "f64" else 4)


def markdown_table() -> str:
    """The table of every packed array and its columns (docs/engine.md, "Arrays")."""
    rows = ["| array | owner | shape | dtype | column | unit | meaning |", "|---|---|---|---|---|---|---|"]
    for a in ARRAYS:
        head = (f"`{a.name}`", a.owner, "(" + ", ".join(a.shape) + ")", f"{a.dtype}" + (f" vec{a.vec}" if a.vec else ""))
        if not a.columns:
            rows.append("| " + " | ".join(head) + f" | | | {a.doc} |")
        for i, c in enumerate(a.columns):
            cells = head if i == 0 else ("", "", "", "")
            note = c.doc + (f" (only with `{c.feature}`)" if c.feature else "")
            rows.append("| " + " | ".join(cells) + f" | `{a.prefix}_{c.name}` | {c.unit} | {note} |")
    return "\n".join(rows)



if __name__ == "__main__":
    write_columns()
