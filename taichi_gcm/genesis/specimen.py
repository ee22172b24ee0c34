"""Specimen files (TOML): what to pack, in millimetres and MPa at the edge, SI inside.

A specimen file has one ``[specimen]`` table::

    [specimen]
    name = "coarse"
    shape = "cylinder"           # or "disc" (Brazilian)
    diameter_mm = 31.7
    height_mm = 63.4             # for shape = "disc": thickness_mm
    d_min_mm = 1.50              # particle DIAMETERS, uniform distribution
    d_max_mm = 2.49
    porosity = 0.35              # sets the particle count (SPEC section 4, step 1)
    seed = 1
    isotropic_stress_MPa = 0.1   # optional, default 0.1 (step 3)
    contact_modulus_GPa = 50.0   # optional, stiffness of the genesis DEM contacts
    description = "..."          # optional

The parameter-set file ``specimens/lac_du_bonnet.toml`` holds the paper's Table 1 sets
(SPEC section 6) as tables ``[GCM-A1]`` etc., and the softening sets ``[GCM-S1]`` ... whose
optional keys ``G_f1_J_m2``, ``G_f2_J_m2`` (fracture energies), ``slit_fraction``,
``slit_gapped_fraction`` (partial bonding) and ``sigma_c_MPa`` (compressive cap) are the
softening law's (docs/engine.md). Unknown keys, missing keys, wrong types,
non-finite or implausible values are :class:`InputError` naming the file and the key.
"""
from __future__ import annotations

import difflib
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from taichi_gcm.errors import InputError
from taichi_gcm.resources import package_dir

if sys.version_info >= (3, 11):
    import tomllib
else:                                   # Python 3.10: the same parser from PyPI
    import tomli as tomllib
from taichi_gcm.materials import Material

SPECIMEN_DIR = package_dir("taichi_gcm.specimens")   # specimens/ in the repository

# Named specimens -> file in SPECIMEN_DIR.
NAMED_SPECIMENS = {
    "coarse": "coarse.toml",
    "fine": "fine.toml",
    "brazilian-coarse": "brazilian-coarse.toml",
    "brazilian-fine": "brazilian-fine.toml",
    "tiny": "tiny.toml",
    "small": "small.toml",
    "tiny-disc": "tiny-disc.toml",
    "small-disc": "small-disc.toml",
}

PARAMETER_FILE = SPECIMEN_DIR / "lac_du_bonnet.toml"

# Accepted porosity of step 1. With the PFC count rule the particles' own solid fraction is
# about 1.06 (1 - n); below 0.25 the half-radius insertion gets slow and the radii must
# shrink by more than 10% to reach a low stress; above 0.60 the set is so loose that the
# radii must grow by more than 15% to jam (random close packing is n ~ 0.36-0.45).
POROSITY_RANGE = (0.25, 0.60)
# Plausible ranges in the file's units; a value outside is most likely a unit mistake.
SPECIMEN_SIZE_MM = (1.0, 10_000.0)
PARTICLE_SIZE_MM = (0.01, 1_000.0)
STRESS_MPA = (1e-4, 100.0)
MODULUS_GPA = (0.1, 1_000.0)
MAX_PARTICLES = 2_000_000

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")


@dataclass(frozen=True)
class SpecimenSpec:
    """What genesis packs (SI units).

    name             : label, also names the cache file
    shape            : "cylinder" or "disc"
    diameter         : specimen diameter [m]
    length           : cylinder height or disc thickness [m]
    d_min, d_max     : particle diameter range [m], uniform distribution
    porosity         : target porosity of step 1 (sets the particle count) [-]
    seed             : random seed
    isotropic_stress : confining stress of step 3 [Pa]
    contact_modulus  : E_c of the genesis DEM contacts [Pa]
    source           : file it came from (not part of the cache key)
    """

    name: str
    shape: str
    diameter: float
    length: float
    d_min: float
    d_max: float
    porosity: float
    seed: int
    isotropic_stress: float = 0.1e6
    contact_modulus: float = 50e9
    description: str = ""
    source: str = field(default="", compare=False)

    @property
    def geometry(self) -> dict:
        """The Assembly geometry dict of this specimen (see taichi_gcm.genesis.assembly)."""
        if self.shape == "cylinder":
            return {"kind": "cylinder", "diameter": self.diameter, "height": self.length,
                    "axis": "z", "centre": [0.0, 0.0, 0.5 * self.length]}
        return {"kind": "disc", "diameter": self.diameter, "thickness": self.length,
                "axis": "y", "centre": [0.0, 0.0, 0.5 * self.diameter]}

    @property
    def volume(self) -> float:
        """Specimen volume [m3]."""
        return math.pi * 0.25 * self.diameter**2 * self.length

    def particle_count(self) -> int:
        """Step 1 count, Potyondy & Cundall (2004): N = 3 V (1 - n) / (4 pi Rbar^3).

        Rbar is the mean radius of the distribution, (d_min + d_max) / 4. This is the rule
        that gives the paper's ~7,800 (coarse) and ~15,600 (fine) particles.
        """
        r_mean = 0.25 * (self.d_min + self.d_max)
        return int(round(3.0 * self.volume * (1.0 - self.porosity) / (4.0 * math.pi * r_mean**3)))

    def cache_fields(self) -> dict:
        """The fields that define the assembly (everything but ``source``/``description``)."""
        return {"name": self.name, "shape": self.shape, "diameter": self.diameter, "length": self.length,
                "d_min": self.d_min, "d_max": self.d_max, "porosity": self.porosity, "seed": self.seed,
                "isotropic_stress": self.isotropic_stress, "contact_modulus": self.contact_modulus}


# key -> (kind, scale to SI, plausible range in file units or None)
_SPEC_KEYS = {
    "name": ("str", None, None),
    "shape": ("str", None, None),
    "description": ("str", None, None),
    "diameter_mm": ("float", 1e-3, SPECIMEN_SIZE_MM),
    "height_mm": ("float", 1e-3, SPECIMEN_SIZE_MM),
    "thickness_mm": ("float", 1e-3, SPECIMEN_SIZE_MM),
    "d_min_mm": ("float", 1e-3, PARTICLE_SIZE_MM),
    "d_max_mm": ("float", 1e-3, PARTICLE_SIZE_MM),
    "porosity": ("float", 1.0, None),
    "seed": ("int", None, None),
    "isotropic_stress_MPa": ("float", 1e6, STRESS_MPA),
    "contact_modulus_GPa": ("float", 1e9, MODULUS_GPA),
}
_SPEC_REQUIRED = ("name", "shape", "diameter_mm", "d_min_mm", "d_max_mm", "porosity", "seed")

_SET_KEYS = {
    "E_tension_GPa": ("float", 1e9, MODULUS_GPA),
    "E_compression_GPa": ("float", 1e9, MODULUS_GPA),
    "eta": ("float", 1.0, (1e-3, 10.0)),
    "sigma_t_MPa": ("float", 1e6, (1e-3, 10_000.0)),
    "tau_MPa": ("float", 1e6, (1e-3, 10_000.0)),
    "mu": ("float", 1.0, None),
    "density_kg_m3": ("float", 1.0, (100.0, 30_000.0)),
    # the softening law's (optional; absent = the brittle law of Table 1)
    "G_f1_J_m2": ("float", 1.0, None),
    "G_f2_J_m2": ("float", 1.0, None),
    "slit_fraction": ("float", 1.0, None),
    "slit_gapped_fraction": ("float", 1.0, None),
    "sigma_c_MPa": ("float", 1e6, (1e-3, 10_000.0)),
}
FRACTURE_ENERGY_J_M2 = (0.0, 1e6)     # above: most likely a unit mistake
_SET_REQUIRED = ("E_tension_GPa", "E_compression_GPa", "eta", "sigma_t_MPa", "tau_MPa", "mu")


def _read_toml(path) -> tuple[Path, dict]:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    raw = path.read_bytes()
    if not raw.strip():
        raise InputError(f"{path}: the file is empty")
    if b"\x00" in raw:
        raise InputError(f"{path}: binary file, expected TOML text")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start}), expected TOML") from None
    try:
        return path, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None


def _unknown(path, where, key, known, value=None):
    if isinstance(value, dict):      # [a.b] or a dotted key: TOML nests a table 'b' in 'a'
        return InputError(f"{path}: [{where}.{key}] is read as a table {key!r} inside [{where}]: TOML splits "
                          f"table names at dots; quote the name, [\"{where}.{key}\"], or use no dot")
    hint = difflib.get_close_matches(key, known, n=1)
    tip = f"; did you mean {hint[0]!r}?" if hint else f"; known keys: {', '.join(known)}"
    return InputError(f"{path}: [{where}] unknown key {key!r}{tip}")


def _value(path, where, key, value, kind, scale, plausible):
    """Check one value's type and range; return it converted to SI."""
    ctx = f"{path}: [{where}] {key}"
    if kind == "str":
        if not isinstance(value, str):
            raise InputError(f"{ctx} must be a string, got {type(value).__name__} {value!r}")
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{ctx} must be an integer, got {type(value).__name__} {value!r}")
        if not 0 <= value < 2**32:
            raise InputError(f"{ctx} must be in [0, 2^32), got {value}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{ctx} must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{ctx} must be finite, got {value}")
    if plausible is not None:
        lo, hi = plausible
        if value <= 0:
            raise InputError(f"{ctx} must be > 0, got {value:g}")
        if not lo <= value <= hi:
            unit = key.rsplit("_", 1)[-1] if "_" in key else ""
            hint = ""
            if unit == "mm" and lo <= value * 1e3 <= hi:
                hint = f" (it looks like metres: {value:g} m = {value * 1e3:g} mm)"
            elif unit == "MPa" and lo <= value * 1e-6 <= hi:
                hint = f" (it looks like Pa: {value:g} Pa = {value * 1e-6:g} MPa)"
            elif unit == "GPa" and lo <= value * 1e-9 <= hi:
                hint = f" (it looks like Pa: {value:g} Pa = {value * 1e-9:g} GPa)"
            raise InputError(f"{ctx} = {value:g} is outside the plausible range [{lo:g}, {hi:g}] {unit}{hint}")
    return value * scale


def _table(path, data, where, keys, required):
    if not isinstance(data, dict):
        raise InputError(f"{path}: [{where}] must be a table, got {type(data).__name__}")
    for key in data:
        if key not in keys:
            raise _unknown(path, where, key, list(keys), data[key])
    for key in required:
        if key not in data:
            raise InputError(f"{path}: [{where}] missing key {key!r}")
    return {key: _value(path, where, key, data[key], *keys[key]) for key in data}


def load_specimen(path) -> SpecimenSpec:
    """Read and validate a specimen file; every problem is an InputError naming file and key."""
    path, doc = _read_toml(path)
    for key in doc:
        if key != "specimen":
            raise _unknown(path, "top level", key, ["specimen"])
    if "specimen" not in doc:
        raise InputError(f"{path}: missing table [specimen]")
    v = _table(path, doc["specimen"], "specimen", _SPEC_KEYS, _SPEC_REQUIRED)

    def bad(key, why):
        return InputError(f"{path}: [specimen] {key} {why}")

    if not _NAME_RE.match(v["name"]):
        raise bad("name", f"must be 1-64 characters of letters, digits, '_', '.', '-', got {v['name']!r}")
    shape = v["shape"]
    if shape not in ("cylinder", "disc"):
        raise bad("shape", f"must be 'cylinder' or 'disc', got {shape!r}")
    length_key, other_key = ("height_mm", "thickness_mm") if shape == "cylinder" else ("thickness_mm", "height_mm")
    if other_key in v:
        raise bad(other_key, f"does not apply to shape = {shape!r} (use {length_key})")
    if length_key not in v:
        raise InputError(f"{path}: [specimen] missing key {length_key!r} (required for shape = {shape!r})")
    lo, hi = POROSITY_RANGE
    if not lo <= v["porosity"] <= hi:
        raise bad("porosity", f"= {v['porosity']:g} is outside the packable range [{lo}, {hi}]")
    if v["d_min_mm"] > v["d_max_mm"]:
        raise bad("d_min_mm", f"({v['d_min_mm'] * 1e3:g} mm) is larger than d_max_mm ({v['d_max_mm'] * 1e3:g} mm)")
    smallest = min(v["diameter_mm"], v[length_key])
    if 2.0 * v["d_max_mm"] > smallest:
        raise bad("d_max_mm", f"({v['d_max_mm'] * 1e3:g} mm) is too large for the specimen: it must be at most "
                              f"half its smallest dimension ({smallest * 1e3:g} mm)")
    spec = SpecimenSpec(name=v["name"], shape=shape, diameter=v["diameter_mm"], length=v[length_key],
                        d_min=v["d_min_mm"], d_max=v["d_max_mm"], porosity=v["porosity"], seed=v["seed"],
                        isotropic_stress=v.get("isotropic_stress_MPa", 0.1e6),
                        contact_modulus=v.get("contact_modulus_GPa", 50e9),
                        description=v.get("description", ""), source=str(path))
    n = spec.particle_count()
    if n > MAX_PARTICLES:
        raise bad("d_min_mm", f"and d_max_mm give {n} particles, more than the {MAX_PARTICLES} NumPy genesis handles")
    if n < 10:
        raise bad("d_max_mm", f"and the specimen size give only {n} particles (at least 10 needed)")
    return spec


def load_parameter_sets(path=PARAMETER_FILE) -> dict[str, Material]:
    """Read parameter sets (tables ``[GCM-A1]`` ...) into Materials keyed by set name."""
    path, doc = _read_toml(path)
    if not doc:
        raise InputError(f"{path}: no parameter set tables")
    sets = {}
    for name, table in doc.items():
        v = _table(path, table, name, _SET_KEYS, _SET_REQUIRED)
        if v["mu"] < 0:
            raise InputError(f"{path}: [{name}] mu must be >= 0, got {v['mu']:g}")
        lo, hi = FRACTURE_ENERGY_J_M2
        for key in ("G_f1_J_m2", "G_f2_J_m2"):
            if key in v and not lo <= v[key] <= hi:
                raise InputError(f"{path}: [{name}] {key} must be in [{lo:g}, {hi:g}] J/m2, got {v[key]:g}")
        if "slit_fraction" in v and not 0 <= v["slit_fraction"] < 1:
            raise InputError(f"{path}: [{name}] slit_fraction must be in [0, 1), got {v['slit_fraction']:g}")
        if "slit_gapped_fraction" in v and not 0 <= v["slit_gapped_fraction"] <= 1:
            raise InputError(f"{path}: [{name}] slit_gapped_fraction must be in [0, 1], "
                             f"got {v['slit_gapped_fraction']:g}")
        try:
            sets[name] = Material(E_tension=v["E_tension_GPa"], E_compression=v["E_compression_GPa"],
                                  eta=v["eta"], sigma_t=v["sigma_t_MPa"], tau=v["tau_MPa"], mu=v["mu"],
                                  density=v.get("density_kg_m3", 2650.0), name=name,
                                  G_f1=v.get("G_f1_J_m2", 0.0), G_f2=v.get("G_f2_J_m2", 0.0),
                                  slit_fraction=v.get("slit_fraction", 0.0), sigma_c=v.get("sigma_c_MPa"),
                                  slit_gapped_fraction=v.get("slit_gapped_fraction", 0.0))
        except InputError as exc:
            raise InputError(f"{path}: [{name}] {exc}") from None
    return sets


def resolve_assembly_spec(name_or_path) -> SpecimenSpec:
    """A named specimen ("coarse", "fine", "brazilian-coarse", ...) or a specimen file path."""
    key = str(name_or_path)
    if key in NAMED_SPECIMENS:
        return load_specimen(SPECIMEN_DIR / NAMED_SPECIMENS[key])
    path = Path(key)
    if path.suffix.lower() == ".toml" or path.is_file():
        return load_specimen(path)
    raise InputError(f"unknown specimen {key!r}: give one of {', '.join(NAMED_SPECIMENS)} or a .toml file")
