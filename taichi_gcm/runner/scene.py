"""Laboratory test scenes (paper section 3, SPEC §5): uniaxial, triaxial, Brazilian.

A scene takes an assembly (positions, radii, bonds, geometry) and a material, and builds
the Model with the walls the test needs: two platens (all tests) and, for a test whose
record asks for one (``LabTest.membrane``: the triaxial test), the servo-controlled membrane
of planar panels. It holds no physics and never switches on a test's name.

Geometry (see ``taichi_gcm.genesis.assembly``): cylinders have axis z from z = 0 to H; the
Brazilian disc has axis y and is loaded along z between platens.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from taichi_gcm.engine.builder import ModelBuilder
from taichi_gcm.engine.schema import DEFAULT_CONTACT_ORDER
from taichi_gcm.errors import InputError
from taichi_gcm.labtests import LAB_TESTS, LabTest, lab_test
from taichi_gcm.labtests.settings import DEFAULTS as RUN_DEFAULTS
from taichi_gcm.materials import Material
from taichi_gcm.engine.model import QUASI_STATIC, Model
from taichi_gcm.engine.schema import DEFAULT_CRACKED_CONTACT

TESTS = tuple(LAB_TESTS)
PLATEN_FACTOR = 1.0          # wall contact stiffness factor of E_c pi R (SPEC §5)
MEMBRANE_FACTOR = 0.1        # "around 10% of the inter-particle stiffness" (paper §3)
# panels are this much wider / taller than their share of the surface: they overlap at their
# edges, so no particle slips between two of them as they move inward
PANEL_WIDTH_OVERLAP = 1.15
PANEL_HEIGHT_OVERLAP = 1.02
# a panel's force ramps to 0 over its overlap with its neighbours (laws.panel_weight): a
# particle that slides onto a panel it already overlaps deeply (a panel further in than its
# neighbours) gets the force with its travel, not in one step (docs/engine.md, "Walls")
PANEL_EDGE_BAND = (1.0 - 1.0 / PANEL_HEIGHT_OVERLAP, 1.0 - 1.0 / PANEL_WIDTH_OVERLAP)


@dataclass(frozen=True)
class SceneSettings:
    """How a lab-test scene is built.

    layout          : local-point layout of the bonds ("gcm5", "pcm", "rings(N,M)")
    alpha           : local damping coefficient
    mode            : "quasi-static" (mass scaling, dt = 1) or "dynamic"
    membrane_sectors, membrane_levels : panels around and along the membrane
    membrane_factor : panel contact stiffness / (E_c pi R)
    contacts        : unbonded frictional contacts between particles (grid search)
    seed            : seed of the bonds' in-plane axes
    cracked_contact : where a cracked point of a gapped pair pushes again, "bond" or
                      "surface" (SPEC §2, engine.laws.CRACKED_CONTACTS)
    energy          : compile in the energy budget (engine/energy.py)
    contact_order   : each particle's unbonded contacts by partner "index" or in "grid" scan
                      order (engine/contacts.py; "grid": the runs of version 0.2.0 and before)
    """

    layout: str = RUN_DEFAULTS["layout"]        # labtests.settings: the run's setting, its why and doc
    alpha: float = RUN_DEFAULTS["alpha"]
    mode: str = QUASI_STATIC
    membrane_sectors: int = 16
    membrane_levels: int = 8
    membrane_factor: float = MEMBRANE_FACTOR
    contacts: bool = True
    seed: int = 0
    cracked_contact: str = DEFAULT_CRACKED_CONTACT
    energy: bool = False
    contact_order: str = DEFAULT_CONTACT_ORDER


@dataclass
class LabScene:
    """A built scene: the Model and what the protocol needs to drive and measure it."""

    test: str
    model: Model
    bottom: int                       # wall index of the fixed platen (normal +z)
    top: int                          # wall index of the loading platen (normal -z)
    membrane: np.ndarray              # wall indices of the membrane panels (empty if none)
    panel_area: np.ndarray            # (n_panels,) nominal area of each panel [m2]
    geometry: dict
    height0: float                    # initial platen gap [m]
    info: dict = field(default_factory=dict)
    panel_level: np.ndarray = field(default_factory=lambda: np.zeros(0, int))   # (n_panels,) level j
    membrane_sectors: int = 0         # panels around (0: no membrane)
    membrane_levels: int = 0          # rings of panels along the axis

    @property
    def lab(self) -> LabTest:
        """The record of this scene's test kind."""
        return LAB_TESTS[self.test]


def build_scene(test: str | LabTest, x, r, edges, geometry: dict, material: Material,
                settings: SceneSettings = SceneSettings()) -> LabScene:
    """Build the Model of a lab test (a name or a LabTest) on an assembly."""
    lab = lab_test(test)
    kind = geometry.get("kind")
    if kind != lab.specimen:
        raise InputError(f"the {lab.name} test needs a {lab.specimen} assembly, got a {kind}")
    x = np.asarray(x, np.float64)
    r = np.asarray(r, np.float64)
    b = ModelBuilder()
    b.add_particles(x, r)
    b.add_bonds(edges, material, layout=settings.layout, seed=settings.seed,
                cracked_contact=settings.cracked_contact)
    z_low = float(np.min(x[:, 2] - r))
    z_high = float(np.max(x[:, 2] + r))
    bottom = b.add_wall((0.0, 0.0, z_low), (0.0, 0.0, 1.0), stiffness_factor=PLATEN_FACTOR, kind=0)
    top = b.add_wall((0.0, 0.0, z_high), (0.0, 0.0, -1.0), stiffness_factor=PLATEN_FACTOR, kind=0)
    membrane, areas, info = [], [], dict(z_low=z_low, z_high=z_high)
    shape = dict(panel_level=np.zeros(0, int))
    if lab.membrane:
        membrane, areas = _add_membrane(b, x, r, geometry, settings, z_low, z_high)
        info["membrane_particles_per_panel"] = panel_coverage(x, r, settings)
        n_s, n_l = settings.membrane_sectors, settings.membrane_levels
        shape = dict(panel_level=np.repeat(np.arange(n_l), n_s), membrane_sectors=n_s, membrane_levels=n_l)
    model = b.finalize(mode=settings.mode, alpha=settings.alpha, servo=lab.membrane,
                       contacts=settings.contacts, energy=settings.energy, contact_order=settings.contact_order)
    return LabScene(test=lab.name, model=model, bottom=bottom, top=top, membrane=np.array(membrane, int),
                    panel_area=np.array(areas), geometry=dict(geometry), height0=z_high - z_low,
                    info=info, **shape)


MIN_PANEL_PARTICLES = 2      # median outer-layer particles per membrane panel (below: refused)


def panel_coverage(x, r, settings: SceneSettings) -> dict:
    """Outer-layer particles (centre within a mean diameter of the specimen's surface)
    in front of each membrane panel: min, median, max over the panels.

    Raises InputError when the median is below ``MIN_PANEL_PARTICLES``: panels that press
    on one particle or none cannot spread the confinement (on the 1,006-particle ``small``
    cylinder, 32 x 16 panels (median 1) never settled the isotropic stage; 16 x 8 has a
    median of 4.5, the 7,800-particle ``coarse`` 21)."""
    n_s, n_l = settings.membrane_sectors, settings.membrane_levels
    rho_i = np.hypot(x[:, 0], x[:, 1])
    rho = np.max(rho_i + r)
    outer = rho_i + r >= rho - 2.0 * np.mean(r)
    z_low, z_high = np.min(x[:, 2] - r), np.max(x[:, 2] + r)
    theta = np.mod(np.arctan2(x[:, 1], x[:, 0]), 2 * np.pi)
    sector = np.minimum((theta / (2 * np.pi) * n_s).astype(int), n_s - 1)
    level = np.clip(((x[:, 2] - z_low) / (z_high - z_low) * n_l).astype(int), 0, n_l - 1)
    counts = np.bincount((level * n_s + sector)[outer], minlength=n_s * n_l)
    cover = dict(min=int(counts.min()), median=float(np.median(counts)), max=int(counts.max()),
                 outer_particles=int(outer.sum()))
    if cover["median"] < MIN_PANEL_PARTICLES:
        most = max(int(outer.sum()) // (2 * MIN_PANEL_PARTICLES), 6)
        raise InputError(
            f"membrane of {n_s} x {n_l} panels on {len(r)} particles: a panel faces a median of "
            f"{cover['median']:g} outer-layer particles (of {cover['outer_particles']}), too few to "
            f"spread the confinement (at least {MIN_PANEL_PARTICLES}); use fewer panels "
            f"(membrane_sectors x membrane_levels <= about {most}, e.g. 8 x 4) or a larger specimen")
    return cover


def _add_membrane(b, x, r, geometry, settings, z_low, z_high):
    """Planar panels tangent to the specimen's outer radius: ``sectors`` around, ``levels``
    along the axis (wall order: level by level from the bottom, sectors counter-clockwise
    from +x). Panels do not interact with each other and overlap slightly at their edges
    (PANEL_WIDTH_OVERLAP, PANEL_HEIGHT_OVERLAP) so no particle can slip between two of them
    as they move inward; their forces ramp to 0 over that overlap (PANEL_EDGE_BAND)."""
    n_s, n_l = settings.membrane_sectors, settings.membrane_levels
    if n_s < 6 or n_l < 1:
        raise InputError(f"membrane needs at least 6 sectors and 1 level, got {n_s} x {n_l}")
    rho = float(np.max(np.hypot(x[:, 0], x[:, 1]) + r))
    height = z_high - z_low
    half_w = rho * np.tan(np.pi / n_s) * PANEL_WIDTH_OVERLAP
    half_h = 0.5 * height / n_l * PANEL_HEIGHT_OVERLAP
    walls, areas = [], []
    for j in range(n_l):
        zc = z_low + (j + 0.5) * height / n_l
        for i in range(n_s):
            th = 2 * np.pi * (i + 0.5) / n_s
            out = np.array([np.cos(th), np.sin(th), 0.0])
            walls.append(b.add_wall(rho * out + [0, 0, zc], -out, stiffness_factor=settings.membrane_factor,
                                    axis1=(0.0, 0.0, 1.0), half1=half_h, half2=half_w, kind=1,
                                    edge_band=PANEL_EDGE_BAND))
            # nominal area: the panel's share of the cylinder surface
            areas.append(2 * np.pi * rho / n_s * height / n_l)
    return walls, areas


@dataclass(frozen=True)
class PanelGeometry:
    """Where the membrane panels go to follow the specimen, and what they press on.

    centre : (n, 3) panel reference points [m] (x, y as they are; z the level's middle)
    half1  : (n,) half heights (along z) [m]; half2 : (n,) half widths [m]
    area   : (n,) contacted area [m2], the panel's share of the deformed cylinder's surface
    """

    centre: np.ndarray
    half1: np.ndarray
    half2: np.ndarray
    area: np.ndarray


def panel_radius(position, normal) -> np.ndarray:
    """Distance of each panel's plane from the specimen axis [m] ((n, 3) reference points
    and inward unit normals, horizontal)."""
    return -np.einsum("ij,ij->i", np.asarray(position, float), np.asarray(normal, float))


def follow_geometry(scene: LabScene, position, normal, z_bottom: float, z_top: float) -> PanelGeometry:
    """The membrane that follows the specimen: with the platens at ``z_bottom`` and
    ``z_top`` and h = (z_top - z_bottom) / levels, the panels of level j span
    [z_bottom + j h, z_bottom + (j + 1) h] (grown by PANEL_HEIGHT_OVERLAP); each panel
    reaches the corners where its plane meets its two neighbours' in the ring, grown by
    PANEL_WIDTH_OVERLAP (``closing_half_width``: rho tan(pi / sectors) when they are at the
    same distance rho from the axis), so a ring still closes around a specimen that bulges
    unevenly; its contacted area is (2 pi rho / sectors) h. ``position``, ``normal``:
    (n_panels, 3), the panels' current reference points and inward normals (wall order of
    ``_add_membrane``: level by level, sectors counter-clockwise)."""
    n_s, n_l = scene.membrane_sectors, scene.membrane_levels
    position = np.asarray(position, float)
    rho = panel_radius(position, normal)
    h = (z_top - z_bottom) / n_l
    centre = position.copy()
    centre[:, 2] = z_bottom + (scene.panel_level + 0.5) * h
    return PanelGeometry(centre=centre, half1=np.full(len(rho), 0.5 * h * PANEL_HEIGHT_OVERLAP),
                         half2=closing_half_width(rho.reshape(n_l, n_s)).ravel() * PANEL_WIDTH_OVERLAP,
                         area=2 * np.pi * rho / n_s * h)


def closing_half_width(rho) -> np.ndarray:
    """Half width [m] a panel needs to reach the corners where its plane meets its two
    neighbours' planes, for rings of panels at distances ``rho`` (levels, sectors) from the
    axis, evenly spaced by D = 2 pi / sectors: along a panel at rho_i, its plane meets that of
    a neighbour at rho_j at (rho_j - rho_i cos D) / sin D from its centre (rho tan(D / 2)
    when rho_j = rho_i); the larger of the two corners, and no less than rho_i tan(D / 2)."""
    rho = np.asarray(rho, float)
    step = 2 * np.pi / rho.shape[-1]
    corners = [(np.roll(rho, k, axis=-1) - rho * np.cos(step)) / np.sin(step) for k in (1, -1)]
    return np.maximum(rho * np.tan(0.5 * step), np.maximum(*corners))


def contacted_area(scene: LabScene, position, normal, half1, z_bottom: float, z_top: float) -> np.ndarray:
    """(n_panels,) area [m2] each panel presses on, whether it follows the specimen or not:
    its share of the cylinder's surface, 2 pi rho / sectors wide, over the part of its own
    height (half1 / PANEL_HEIGHT_OVERLAP either side of its centre) between the platens.
    A fixed panel of an end ring loses the height the specimen lost."""
    rho = panel_radius(position, normal)
    z = np.asarray(position, float)[:, 2]
    half = np.asarray(half1, float) / PANEL_HEIGHT_OVERLAP
    height = np.clip(np.minimum(z + half, z_top) - np.maximum(z - half, z_bottom), 0.0, None)
    return 2 * np.pi * rho / scene.membrane_sectors * height
