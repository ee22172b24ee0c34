"""The run directory's file formats, declared once (no NumPy, no Taichi: the renderer reads it).

Written by ``taichi_gcm.rundir.writer`` (and the cube scene), read by ``taichi_gcm.rundir.reader`` (the
one reader: renderer, analysis, envelope, table2, resume and the API read through it); the files are
described in docs/render.md ("Outputs").

history.csv, one row per record, compression positive:
    step, axial_strain, lateral_strain, volumetric_strain (= axial + 2 lateral), axial_stress_MPa
    (platen load / initial section; Brazilian: the splitting stress 2P / (pi D t)), confinement_MPa
    (the membrane's mean: panel force / panel area, the area each panel's servo holds it on),
    cracks_tension, cracks_shear (cumulative broken points), platen_disp_m, load_N (the platens'
    mean reaction) -- the first ten, HISTORY_BASE_COLUMNS, what every reader needs -- then
    axial_stress_corrected_MPa (platen load / current section pi (R (1 - lateral_strain))^2),
    gauge_axial_strain (shortening between the mean z of the specimen's end slabs over its value
    at the start of loading), gauge_lateral_strain (minus the radial strain of a mid-height ring
    of outer particles; labtests.measure.gauge_sets), gap_compression_share (the share of all
    compressive point force carried by cracked points whose particle surfaces are apart:
    engine.energy.compression_across_gaps), energy_residual ((W - sum) / W of the energy
    budget, nan unless the run has it), platen_rate_m_per_step (the loading platen's speed,
    which adaptive loading changes). Columns a test does not measure (the
    Brazilian disc has no gauges and no section; the cube scene writes the first ten only) hold
    nan. Readers read columns by name.
membrane.csv (tests with a membrane and a confinement > 0), one row per loading record:
    step, axial_strain, then per ring of panels (ring_0 the bottom level) the confinement it
    holds (the ring's panel force over its contacted area, ``runner.scene.contacted_area``)
    over the target confinement (1 = held)
energy.csv (runs with --energy), one row per record: step, axial_strain, the terms of the energy
    budget in J (ENERGY_TERMS: W = boundary_work + panel_edge_work + wall_host_work + mass_scaling
    = strain_intact + strain_cracked + strain_contacts + strain_walls - strain_initial + kinetic
    + damping + friction_points + friction_contacts + released) and the residual (W - sum) / W
cracks.csv, one row per broken local point (sorted by step, bond, point):
    bond, point, mode (one of CRACK_MODES), step, x, y, z (the point [m]), nx, ny, nz (the bond's
    unit normal), rb (the bond radius [m])
"""

HISTORY_BASE_COLUMNS = ("step", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_MPa",
                        "confinement_MPa", "cracks_tension", "cracks_shear", "platen_disp_m", "load_N")
HISTORY_COLUMNS = HISTORY_BASE_COLUMNS + ("axial_stress_corrected_MPa", "gauge_axial_strain",
                                          "gauge_lateral_strain", "gap_compression_share", "energy_residual",
                                          "platen_rate_m_per_step")
MEMBRANE_FILE = "membrane.csv"
ENERGY_FILE = "energy.csv"
# the energy budget's terms [J] (engine/energy.py, docs/engine.md "Energy budget")
ENERGY_TERMS = ("boundary_work", "panel_edge_work", "wall_host_work", "mass_scaling", "strain_intact",
                "strain_cracked", "strain_contacts", "strain_walls", "strain_initial", "kinetic", "damping",
                "friction_points", "friction_contacts", "released")
ENERGY_COLUMNS = ("step", "axial_strain") + tuple(f"{t}_J" for t in ENERGY_TERMS) + ("residual",)
CRACK_COLUMNS = ("bond", "point", "mode", "step", "x", "y", "z", "nx", "ny", "nz", "rb")
CRACK_MODES = ("tension", "shear")
SNAPSHOT_DIR = "snapshots"         # snapshots/step_<solver step, 8 digits>.npz
CHECKPOINT_DIR = "checkpoints"     # checkpoints/ckpt-<solver step, 10 digits>.ckpt (rundir.checkpoint)


def membrane_columns(levels: int) -> tuple:
    """The columns of membrane.csv for a membrane of ``levels`` rings."""
    return ("step", "axial_strain") + tuple(f"ring_{j}" for j in range(levels))
