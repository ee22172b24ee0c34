"""result.json of a lab test: what the run measured, what it ran with, what it cost.

The test's own fields come from its record (``LabTest.results``: E and nu of a compression
test, sigma_t of a Brazilian test); the failure process from the crack analytics
(``taichi_gcm.analysis``, on the host, after the run). What a run was asked with and where
it ran (provenance) and the committed study's error bound for its settings are added by
the caller (``runner.run``, ``runner.request``): this module reads only the finished run.
"""
from __future__ import annotations

from dataclasses import asdict

import numpy as np

from taichi_gcm.engine.backend import current_settings


def assemble_result(scene, load, solver, history, wall_s: float, status: str, label: dict,
                    energy_log=None) -> dict:
    """The result dict of a finished (or capped) run of ``scene`` under ``load`` (with
    ``energy_log``, the energy.csv rows: the budget's summary)."""
    m, lab = scene.model, scene.lab
    ten, she = solver.crack_counts()
    res = dict(test=lab.name, params=label.get("params", m.material.name if m.material else None),
               assembly=label.get("assembly"), n_particles=m.n_particles, n_bonds=m.n_bonds,
               points_per_bond=m.n_points, layout=m.layout_name,
               cracked_contact=m.features.bond_law.cracked_contact, contact_order=solver.contact_order,
               confinement_MPa=load.confinement / 1e6, steps=solver.state.step, wall_s=wall_s,
               cracks_tension=ten, cracks_shear=she, status=status,
               rate_m_per_step=load.rate_for(lab), alpha=m.alpha, mode=m.mode,
               geometry=scene.geometry)
    if history.rows:
        strain = history.column("axial_strain")
        stress = history.column("axial_stress_MPa") * 1e6
        ipk = int(np.argmax(stress))
        res["peak_MPa"] = float(stress[ipk] / 1e6)
        res["strain_at_peak"] = float(strain[ipk])
        res.update(lab.results(strain, stress, history.column("lateral_strain"), history.column("load_N"),
                               load.confinement, columns=history.columns()))
        gap = history.column("gap_compression_share")
        res["gap_compression_share"] = dict(at_peak=float(gap[ipk]), max=float(np.nanmax(gap)), end=float(gap[-1]),
                                            meaning="share of all compressive point force carried by cracked "
                                                    "points whose particle surfaces are apart")
        res["rate_control"] = load.rate_control_for(lab)
        rate = history.column("platen_rate_m_per_step")
        if res["rate_control"] != "fixed":
            fast = rate > load.rate_for(lab) * (1 + 1e-12)
            res["adaptive_loading"] = dict(fastest_m_per_step=float(np.max(rate)),
                                           records_faster=int(np.sum(fast)), records=len(rate))
    if energy_log is not None and energy_log.rows:
        res["energy"] = energy_summary(energy_log)
    res.update(_memory(m, solver))
    # the record the step kernel was compiled for (features.Features), with the scene's counts
    res["compiled_features"] = dict(solver.features.as_dict(), n_walls=m.n_walls,
                                    membrane_panels=int(len(scene.membrane)), storage=solver.storage)
    if "membrane_particles_per_panel" in scene.info:
        res["membrane_particles_per_panel"] = scene.info["membrane_particles_per_panel"]
    res["neighbour_rebuilds"] = solver.rebuilds
    res["load_settings"] = dict(asdict(load), rate=load.rate_for(lab), rate_control=load.rate_control_for(lab),
                                max_strain=load.max_strain_for(lab))
    res["settings"] = dict(layout=m.layout_name, rate_m_per_step=res["rate_m_per_step"], alpha=m.alpha,
                           mode=m.mode, **current_settings())
    return res


ENERGY_FROM = 0.01     # residuals are reported once the boundary work is 1% of its final value


def energy_summary(energy_log) -> dict:
    """The energy budget at the end of the run [J] and its residual (W - sum) / W: at the end
    and the largest over the records once W (the boundary work with the panels' edge and host
    work and the mass scaling's) is ENERGY_FROM of its final value (before, W is a few steps'
    worth and its ratio meaningless)."""
    cols = energy_log.columns()
    work = cols["boundary_work_J"] + cols["panel_edge_work_J"] + cols["wall_host_work_J"] + cols["mass_scaling_J"]
    late = np.abs(work) >= ENERGY_FROM * abs(work[-1]) if work[-1] != 0 else np.zeros(len(work), bool)
    residual = cols["residual"]
    return dict(terms_J={k[:-2]: float(v[-1]) for k, v in cols.items() if k.endswith("_J")},
                residual_end=float(residual[-1]),
                residual_max_abs=float(np.nanmax(np.abs(residual[late]))) if late.any() else float("nan"),
                residual_from_work_fraction=ENERGY_FROM)


def isotropic_summary(driver) -> dict:
    """How the isotropic stage of a confined test ended (steps, worst group error)."""
    window = driver.iso_window
    return dict(steps=driver.iso_steps, worst_group_error=driver.err_groups,
                group_stress_over_target=None if window is None else np.mean(window, axis=0).tolist(),
                groups="bottom platen, top platen, then one ring of panels per level")


def crack_analysis(scene, cracks: dict, history: dict, x_initial: np.ndarray) -> dict:
    """The crack analytics of the run (``analysis.crack_analytics``, compact): bonds cracked
    by region, sigma_ci / sigma_cd, fabric, events and b-value, macro-fracture planes."""
    from taichi_gcm.analysis import bond_centres, crack_analytics
    m = scene.model
    r = m.host["r"]
    centres = bond_centres(x_initial, r, m.host["bonds"]) if m.n_bonds else np.zeros((0, 3))
    return crack_analytics(cracks, history, scene.geometry, m.n_bonds, m.n_points, test=scene.lab.name,
                           bond_centres=centres, particle_radius=float(np.mean(r)))


def _memory(m, solver) -> dict:
    model_mem, state_mem = m.memory_bytes(), solver.state.memory_bytes()
    per_point = model_mem["bond_const"] + state_mem["point_f"] + state_mem["point_int"] + state_mem["bond_vec"]
    return dict(memory_bytes=dict(model=sum(model_mem.values()), state=sum(state_mem.values()),
                                  per_particle=(sum(model_mem.values()) + sum(state_mem.values())) / m.n_particles,
                                  per_bond_point=per_point / max(m.n_bonds * m.n_points, 1)),
                allocated={**{f"model.{k}": v for k, v in model_mem.items()},
                           **{f"state.{k}": v for k, v in state_mem.items()}})
