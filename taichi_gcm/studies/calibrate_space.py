"""What ``taichi-gcm calibrate`` fits: the macro targets, the free micro-parameters, the
normalised space the optimiser walks in, and the residuals.

**Targets** (SPEC §6, Lac du Bonnet granite, by default): each a value and a tolerance in
its own unit. A scale quantity (E, q_u, sigma_t, c, q_u/sigma_t) is compared by its log
ratio, ``r = ln(m / t) / ln(1 + tol / t)``; nu and phi by their difference, ``r = (m - t) / tol``.
So ``|r| = 1`` is a miss by exactly the tolerance, and the tolerance is the target's weight.
A quantity the runs could not give (no peak, no Mohr-Coulomb fit) counts ``MISSING_RESIDUAL``.

**Parameters** (``PARAMETERS``): a Material field (or two: ``E_c`` sets both moduli, keeping
the base set's tension/compression ratio) in its file unit, with default bounds and a scale.
The optimiser sees ``u`` in [0, 1]: ``u = ln(p / lo) / ln(hi / lo)`` on a log scale (moduli,
strengths: a step is a factor) and ``(p - lo) / (hi - lo)`` on a linear one (friction, fracture
energies and fractions, which may be 0). A point is rounded to ``GRID`` of its bound range
(log: relative) before it is run, so a restarted search names the same evaluations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from taichi_gcm.materials import Material
from taichi_gcm.errors import InputError

MISSING_RESIDUAL = 10.0     # a target the runs could not measure: ten tolerances off
GRID = 1e-4                 # a point's resolution, as a fraction of its bound range (log: relative)


@dataclass(frozen=True)
class Target:
    """A macro property to match: ``name`` is its key in a campaign row (campaign.COLUMNS)."""

    name: str
    value: float
    tolerance: float
    log: bool
    label: str
    unit: str
    needs_triaxials: bool = False

    def residual(self, measured) -> float:
        """The miss in tolerances (module docstring); MISSING_RESIDUAL when not measured."""
        if measured is None or not isinstance(measured, (int, float)) or not math.isfinite(measured):
            return MISSING_RESIDUAL
        if self.log:
            if measured <= 0:
                return MISSING_RESIDUAL
            return math.log(measured / self.value) / math.log1p(self.tolerance / self.value)
        return (measured - self.value) / self.tolerance


# Lac du Bonnet granite (SPEC §6) and the tolerances of issue 17's goal on the coarse specimen:
# E +-10 %, nu +-0.04, q_u +-10 %, sigma_t up to 13.3 MPa, phi down to 52 deg, c +-10 MPa
GRANITE = (Target("E_GPa", 69.0, 6.9, True, "E", "GPa"),
           Target("nu", 0.26, 0.04, False, "nu", ""),
           Target("qu_MPa", 200.0, 20.0, True, "q_u", "MPa"),
           Target("sigma_t_MPa", 9.3, 4.0, True, "sigma_t", "MPa"),
           Target("phi_deg", 59.0, 7.0, False, "phi", "deg", needs_triaxials=True),
           Target("c_MPa", 30.0, 10.0, True, "c", "MPa", needs_triaxials=True))
# an optional seventh (off by default: q_u and sigma_t already hold it): the rock's 21.5
RATIO = Target("qu_over_sigma_t", 21.5, 6.5, True, "q_u/sigma_t", "")
TARGETS = {t.label: t for t in (*GRANITE, RATIO)}
# what a value may be for the target to describe a rock at all
_PHYSICAL = {"E_GPa": (0.0, math.inf), "nu": (-1.0, 0.5), "qu_MPa": (0.0, math.inf), "sigma_t_MPa": (0.0, math.inf),
             "phi_deg": (0.0, 90.0), "c_MPa": (0.0, math.inf), "qu_over_sigma_t": (1.0, math.inf)}


def check_targets(targets) -> tuple:
    """The targets if each is a finite value inside its physical range with a tolerance > 0, no
    quantity twice, at least one, and sigma_t below q_u (a rock is stronger in compression);
    InputError naming the target otherwise."""
    targets = tuple(targets)
    if not targets:
        raise InputError("no target left to fit: give at least one of " + ", ".join(TARGETS))
    names = [t.name for t in targets]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"target {', '.join(twice)} given more than once")
    for t in targets:
        lo, hi = _PHYSICAL[t.name]
        if not (isinstance(t.value, (int, float)) and math.isfinite(t.value) and lo < t.value < hi):
            unit = f" {t.unit}" if t.unit else ""
            raise InputError(f"target {t.label} = {t.value!r}{unit} is impossible: it must lie in ({lo:g}, {hi:g}){unit}")
        if not (isinstance(t.tolerance, (int, float)) and math.isfinite(t.tolerance) and t.tolerance > 0):
            raise InputError(f"target {t.label}: the tolerance must be a finite number > 0, got {t.tolerance!r}")
    by = {t.name: t.value for t in targets}
    if "qu_MPa" in by and "sigma_t_MPa" in by and by["sigma_t_MPa"] >= by["qu_MPa"]:
        raise InputError(f"targets sigma_t {by['sigma_t_MPa']:g} MPa >= q_u {by['qu_MPa']:g} MPa are impossible: "
                         "no rock is as strong in tension as in compression")
    return targets


def parse_target(label: str, text: str) -> Target | None:
    """``VALUE``, ``VALUE:TOLERANCE`` or ``off`` for the target ``label`` (CLI flags); None for off."""
    base = TARGETS[label]
    text = str(text).strip()
    if text.lower() in ("off", "none", ""):
        return None
    value, _, tol = text.partition(":")
    try:
        value = float(value)
        tol = float(tol) if tol.strip() else base.tolerance
    except ValueError:
        raise InputError(f"target {label}: expected VALUE or VALUE:TOLERANCE (or off), got {text!r}") from None
    from dataclasses import replace
    return replace(base, value=value, tolerance=tol)


@dataclass(frozen=True)
class Parameter:
    """A free micro-parameter: its Material field(s), file unit (``factor`` to SI), default
    bounds in that unit, its scale, and the smallest and largest values the law accepts."""

    name: str
    fields: tuple
    unit: str
    factor: float
    lo: float
    hi: float
    log: bool
    floor: float            # the law's own range: lo >= floor (log: lo > floor)
    ceiling: float = math.inf
    doc: str = ""


PARAMETERS = {p.name: p for p in (
    Parameter("E_c", ("E_compression", "E_tension"), "GPa", 1e9, 20.0, 150.0, True, 0.0,
              doc="contact modulus (eq. 19); the tension modulus keeps the base set's ratio"),
    Parameter("eta", ("eta",), "", 1.0, 0.1, 1.0, True, 0.0, doc="Ks / Kn"),
    Parameter("sigma_t", ("sigma_t",), "MPa", 1e6, 5.0, 80.0, True, 0.0, doc="bond tensile strength (eq. 20)"),
    Parameter("tau", ("tau",), "MPa", 1e6, 10.0, 200.0, True, 0.0, doc="bond cohesion (eq. 20)"),
    Parameter("mu", ("mu",), "", 1.0, 0.0, 1.5, False, 0.0, doc="friction coefficient"),
    Parameter("G_f1", ("G_f1",), "J/m2", 1.0, 0.0, 1000.0, False, 0.0, 1e6, doc="mode I fracture energy"),
    Parameter("G_f2", ("G_f2",), "J/m2", 1.0, 0.0, 5000.0, False, 0.0, 1e6, doc="mode II fracture energy"),
    Parameter("slit_fraction", ("slit_fraction",), "", 1.0, 0.0, 0.8, False, 0.0, 0.999,
              doc="fraction of local points unbonded"),
    Parameter("slit_gapped_fraction", ("slit_gapped_fraction",), "", 1.0, 0.0, 1.0, False, 0.0, 1.0,
              doc="fraction of gapped bonds unbonded"),
    Parameter("sigma_c", ("sigma_c",), "MPa", 1e6, 50.0, 2000.0, True, 0.0,
              doc="compressive cap of the friction term (a base set without one starts at the upper bound)"),
)}
DEFAULT_FREE = ("E_c", "eta", "sigma_t", "tau", "mu", "G_f2", "slit_gapped_fraction")


@dataclass(frozen=True)
class Space:
    """The free parameters with their bounds (file units) around a base Material."""

    base: Material
    names: tuple
    lo: tuple
    hi: tuple

    @property
    def params(self) -> tuple:
        return tuple(PARAMETERS[n] for n in self.names)

    def value(self, material: Material, name: str) -> float:
        """A parameter of ``material`` in its file unit (a missing cap reads as the upper bound)."""
        p = PARAMETERS[name]
        v = getattr(material, p.fields[0])
        if v is None:
            return self.hi[self.names.index(name)] if name in self.names else math.nan
        return v / p.factor

    def to_unit(self, values) -> np.ndarray:
        """File-unit values of the free parameters -> u in [0, 1] (clipped)."""
        u = []
        for p, lo, hi, v in zip(self.params, self.lo, self.hi, values):
            u.append(math.log(v / lo) / math.log(hi / lo) if p.log else (v - lo) / (hi - lo))
        return np.clip(np.array(u, float), 0.0, 1.0)

    def from_unit(self, u) -> tuple:
        """u in [0, 1] -> file-unit values of the free parameters, rounded to GRID."""
        out = []
        for p, lo, hi, x in zip(self.params, self.lo, self.hi, np.clip(np.asarray(u, float), 0.0, 1.0)):
            if p.log:
                v = lo * (hi / lo) ** x
                v = float(f"{v:.{-int(math.log10(GRID))}g}")              # GRID relative
            else:
                step = GRID * (hi - lo)
                v = lo + round((x * (hi - lo)) / step) * step
                v = float(f"{v:.12g}")
            out.append(min(max(v, lo), hi))
        return tuple(out)

    def material(self, values, name: str) -> Material:
        """The base Material with the free parameters set to ``values`` (file units)."""
        changes = {}
        for p, v in zip(self.params, values):
            if p.name == "E_c":
                ratio = self.base.E_tension / self.base.E_compression
                changes.update(E_compression=v * p.factor, E_tension=float(f"{v * ratio:.12g}") * p.factor)
            else:
                changes[p.fields[0]] = v * p.factor
        return self.base.with_(name=name, **changes)

    def start(self) -> np.ndarray:
        """u of the base set (clipped into the bounds)."""
        return self.to_unit([min(max(self.value(self.base, n), lo), hi)
                             for n, lo, hi in zip(self.names, self.lo, self.hi)])


def make_space(base: Material, free, bounds=None) -> Space:
    """The free parameters ``free`` (names of PARAMETERS) with ``bounds`` ({name: (lo, hi)},
    file units) over the defaults; InputError for an unknown name, a name twice, a bound for a
    parameter that is not free, or bounds outside the law's range, reversed or not finite."""
    free = tuple(free)
    bounds = dict(bounds or {})
    if not free:
        raise InputError("--free names no parameter; known: " + ", ".join(PARAMETERS))
    unknown = [n for n in (*free, *bounds) if n not in PARAMETERS]
    if unknown:
        raise InputError(f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(PARAMETERS)}")
    twice = sorted({n for n in free if free.count(n) > 1})
    if twice:
        raise InputError(f"--free names {', '.join(twice)} more than once")
    fixed = [n for n in bounds if n not in free]
    if fixed:
        raise InputError(f"--bounds for {', '.join(fixed)}, which --free does not name")
    lo, hi = [], []
    for n in free:
        p = PARAMETERS[n]
        a, b = bounds.get(n, (p.lo, p.hi))
        unit = f" {p.unit}" if p.unit else ""
        if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in (a, b)):
            raise InputError(f"--bounds {n}: bounds must be finite numbers, got {a!r}:{b!r}")
        if a < p.floor or (p.log and a <= p.floor):
            raise InputError(f"--bounds {n}: the lower bound {a:g}{unit} must be {'>' if p.log else '>='} "
                             f"{p.floor:g} ({p.doc})")
        if b > p.ceiling:
            raise InputError(f"--bounds {n}: the upper bound {b:g}{unit} must be <= {p.ceiling:g} ({p.doc})")
        if not a < b:
            raise InputError(f"--bounds {n}: the lower bound {a:g} must be below the upper bound {b:g}")
        lo.append(float(a))
        hi.append(float(b))
    return Space(base, free, tuple(lo), tuple(hi))


def parse_bounds(text: str) -> dict:
    """``NAME=LO:HI,...`` -> {name: (lo, hi)}; InputError on a malformed item."""
    out = {}
    for item in (s.strip() for s in str(text).split(",")):
        if not item:
            continue
        name, eq, rng = item.partition("=")
        lo, colon, hi = rng.partition(":")
        try:
            if not (eq and colon):
                raise ValueError
            out[name.strip()] = (float(lo), float(hi))
        except ValueError:
            raise InputError(f"--bounds: expected NAME=LO:HI, got {item!r}") from None
    return out


def residuals(targets, macros: dict) -> np.ndarray:
    """(T,) the miss of each target in tolerances (Target.residual)."""
    return np.array([t.residual(macros.get(t.name)) for t in targets], float)


def fit_error(r) -> float:
    """The fit error of a residual vector: its root mean square (1 = every target off by its
    tolerance)."""
    r = np.asarray(r, float)
    return float(np.sqrt(np.mean(r * r)))
