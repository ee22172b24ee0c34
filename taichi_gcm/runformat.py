"""The run directory's file formats, declared once (no NumPy, no Taichi: the renderer reads it).

Written by ``taichi_gcm.runio`` (and the cube scene), read by ``taichi_gcm.render.run_io`` and
``taichi_gcm.analysis.runfiles``; the files are described in docs/render.md ("Outputs").

history.csv, one row per record, compression positive:
    step, axial_strain, lateral_strain, volumetric_strain (= axial + 2 lateral), axial_stress_MPa
    (platen load / section; Brazilian: the splitting stress 2P / (pi D t)), confinement_MPa (the
    membrane's mean), cracks_tension, cracks_shear (cumulative broken points), platen_disp_m,
    load_N (the platens' mean reaction)
cracks.csv, one row per broken local point (sorted by step, bond, point):
    bond, point, mode (one of CRACK_MODES), step, x, y, z (the point [m]), nx, ny, nz (the bond's
    unit normal), rb (the bond radius [m])
"""

HISTORY_COLUMNS = ("step", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_MPa",
                   "confinement_MPa", "cracks_tension", "cracks_shear", "platen_disp_m", "load_N")
CRACK_COLUMNS = ("bond", "point", "mode", "step", "x", "y", "z", "nx", "ny", "nz", "rb")
CRACK_MODES = ("tension", "shear")
