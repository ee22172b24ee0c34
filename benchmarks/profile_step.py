"""Where a step's time goes: the phases of ``kernels.advance`` timed as separate kernels.

    python -m benchmarks.profile_step [--specimen coarse] [--layout gcm5] [--threads 2] [--steps 300]
                                      [--storage fields]

The step kernel is one launch of several parallel loops. Here each phase is wrapped in
its own kernel (same ``ti.func`` bodies, same arguments) and the three are run in the
step's order, ``ti.sync()`` after each, for ``--steps`` steps of the uniaxial scene, so
the state evolves exactly as in a real run. Also timed on the same state:

* ``advance``: the fused step as the solver runs it (its time minus the sum of the
  phases is what fusing saves);
* ``launch``: ``advance`` on a frozen state (every loop body exits at once): Python
  argument handling, the launch and the dispatch of each parallel loop;
* ``integrate, no walls``: the integrate phase compiled without walls (its difference to
  ``integrate`` is the cost of the wall loops; run last, on a scratch copy of the state);
* ``rebuild``: one contact + wall-list rebuild (``Solver.rebuild_contacts``), and how often
  one is needed in the run.
"""

import argparse
import dataclasses
import json
import os
import sys
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--specimen", default="coarse")
    p.add_argument("--layout", default="gcm5")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--storage", default="fields", choices=["ndarray", "fields"],
                   help="where the hot arrays live (taichi_gcm/engine/fields.py, Storage)")
    p.add_argument("--json")
    args = p.parse_args(argv)
    from taichi_gcm.engine import backend
    backend.init("cpu", threads=args.threads)
    import numpy as np
    import taichi as ti
    from taichi_gcm.engine import columns
    from taichi_gcm.engine.bonds import bond_phase
    from taichi_gcm.engine.fields import StepModel, StepState
    from taichi_gcm.engine.integrate import integrate_phase
    from taichi_gcm.engine.contacts import contact_phase
    from taichi_gcm.materials import parameter_set
    from taichi_gcm.runner.scene import SceneSettings, build_scene
    from taichi_gcm.engine.solver import Solver
    from taichi_gcm.engine.fields import STORAGES, nd_f, nd_f2, nd_i, nd_i2, nd_v3_2
    h = STORAGES[args.storage]             # annotations of the hot arrays
    from benchmarks.specimens import specimen

    @ti.kernel
    def k_integrate(particle_const: h.f2, particle_kind: h.i, csr: h.i,
                    wall_geom: nd_v3_2, wall_const: nd_f2, contact_const: nd_f, dt: ti.f64, alpha: ti.f64,
                    max_move: ti.f64, step: ti.i32, features: ti.template(), particle: h.v3_2, bond_vec: h.v3_2,
                    wall: nd_v3_2, wall_load: nd_f2, flags: nd_i, contact_vec: nd_v3_2, contact_csr: nd_i,
                    wall_lists: nd_i):
        model = ti.static(StepModel(particle_const=particle_const, particle_kind=particle_kind, csr=csr,
                                    wall_geom=wall_geom, wall_const=wall_const, contact_const=contact_const))
        state = ti.static(StepState(particle=particle, bond_vec=bond_vec, wall=wall, wall_load=wall_load,
                                    flags=flags, contact_vec=contact_vec, contact_csr=contact_csr,
                                    wall_lists=wall_lists))
        integrate_phase(model, state, dt, alpha, max_move, step, features)

    @ti.kernel
    def k_bond(bond_ab: h.i2, bond_const: h.f2, layout: h.f2, particle_const: h.f2, particle: h.v3_2,
               dt: ti.f64, step: ti.i32, features: ti.template(),
               bond_vec: h.v3_2, point_f: h.f3, point_int: h.i3, flags: nd_i, log: nd_f2):
        model = ti.static(StepModel(bond_ab=bond_ab, bond_const=bond_const, layout=layout,
                                    particle_const=particle_const))
        state = ti.static(StepState(particle=particle, bond_vec=bond_vec, point_f=point_f, point_int=point_int,
                                    flags=flags, log=log))
        bond_phase(model, state, dt, step, features)

    @ti.kernel
    def k_contact(contact_pair: nd_i2, contact_const: nd_f, particle_const: h.f2, particle: h.v3_2,
                  dt: ti.f64, flags: nd_i, contact_vec: nd_v3_2):
        contact_phase(contact_pair, contact_const, particle_const, particle, dt, False, False, flags, contact_vec)

    d = specimen(args.specimen)
    geometry = {"kind": "cylinder", "diameter": float(d["diameter"]), "height": float(d["height"])}
    scene = build_scene("uniaxial", d["x"], d["r"], np.sort(d["edges"], axis=1), geometry,
                        parameter_set("GCM-A1"), SceneSettings(layout=args.layout))
    m = scene.model
    sv = Solver(m, storage=args.storage)
    st = sv.state
    st.set_wall_velocity([scene.top], [[0.0, 0.0, -0.25e-8]])
    sv.step(200)
    mn, sn = sv.model_arrays, st.nd
    # the phases on their own: parallel loops, no servo or applied forces (as before Features)
    phase_features = dataclasses.replace(sv.features, serial=False, servo=False, external=False)

    def integrate(walls=True):
        k_integrate(mn["particle_const"], mn["particle_kind"], mn["csr"], mn["wall_geom"],
                    mn["wall_const"], mn["contact_const"], m.dt, m.alpha, m.max_move, st.step,
                    dataclasses.replace(phase_features, walls=walls and m.n_walls > 0), sn["particle"],
                    sn["bond_vec"], sn["wall"],
                    sn["wall_load"], sn["flags"], sn["contact_vec"], sn["contact_csr"], sn["wall_lists"])

    def bonds():
        k_bond(mn["bond_ab"], mn["bond_const"], mn["layout"], mn["particle_const"], sn["particle"], m.dt,
               st.step + 1, phase_features, sn["bond_vec"], sn["point_f"], sn["point_int"],
               sn["flags"], sn["log"])

    def contacts():
        k_contact(sn["contact_pair"], mn["contact_const"], mn["particle_const"], sn["particle"], m.dt,
                  sn["flags"], sn["contact_vec"])

    # compile
    integrate(); bonds(); contacts(); integrate(False); ti.sync()
    sv.check()
    phases = {"integrate": 0.0, "bonds": 0.0, "contacts": 0.0}
    cpu = {"integrate": 0.0, "bonds": 0.0, "contacts": 0.0}
    load0 = os.getloadavg()[0]
    n = args.steps
    for _ in range(n):
        for name, fn in (("integrate", integrate), ("bonds", bonds), ("contacts", contacts)):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            ti.sync()
            phases[name] += time.perf_counter() - t0
            cpu[name] += time.process_time() - c0
        st.step += 1
    sv.check()
    t0, c0 = time.perf_counter(), time.process_time()
    sv.step(n)
    t_adv, c_adv = time.perf_counter() - t0, time.process_time() - c0
    # rebuild cost, and how many steps one lasts at the default platen rate
    t0 = time.perf_counter()
    sv.rebuild_contacts()
    t_rebuild = time.perf_counter() - t0
    skin = m.info["skin"]
    steps_per_rebuild = 0.5 * skin / 0.25e-8
    # launch + dispatch cost: a frozen state skips every loop body
    flags = sn["flags"].to_numpy()
    saved = flags.copy()
    flags[columns.FL_FROZEN] = 1
    sn["flags"].from_numpy(flags)
    t0 = time.perf_counter()
    sv.step(n)
    t_launch = time.perf_counter() - t0
    sn["flags"].from_numpy(saved)
    # integrate without the wall loops (scratch: the state is not used afterwards)
    t0 = time.perf_counter()
    for _ in range(n):
        integrate(False)
    ti.sync()
    t_nowall = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    ms = lambda t: 1e3 * t / n
    rows = dict(integrate=ms(phases["integrate"]), bonds=ms(phases["bonds"]), contacts=ms(phases["contacts"]),
                phases_sum=ms(sum(phases.values())), advance=ms(t_adv), launch_frozen=ms(t_launch),
                integrate_no_walls=ms(t_nowall), walls=ms(phases["integrate"] - t_nowall),
                rebuild_ms=1e3 * t_rebuild, steps_per_rebuild=steps_per_rebuild,
                rebuild_per_step=1e3 * t_rebuild / steps_per_rebuild,
                cpu_integrate=ms(cpu["integrate"]), cpu_bonds=ms(cpu["bonds"]), cpu_contacts=ms(cpu["contacts"]),
                cpu_advance=ms(c_adv))
    n_contacts = int(sn["flags"].to_numpy()[columns.FL_N_CONTACTS])
    out = dict(specimen=args.specimen, layout=args.layout, threads=args.threads, storage=args.storage, steps=n,
               n_particles=m.n_particles, n_bonds=m.n_bonds, n_points=m.n_points, n_candidates=n_contacts,
               load=(load0, load1), ms_per_step=rows)
    print(f"{args.specimen} {args.layout} {args.storage} {args.threads} thread(s), {n} steps, load {load0:.1f}-{load1:.1f}, "
          f"{m.n_bonds} bonds x {m.n_points} points, {n_contacts} contact candidates")
    for k, v in rows.items():
        unit = "" if k == "steps_per_rebuild" else " ms"
        print(f"  {k:20s} {v:10.3f}{unit}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    print("PROFILE " + json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
