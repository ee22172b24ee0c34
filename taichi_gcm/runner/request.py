"""One lab-test run from names and numbers: resolve the assembly and parameter set,
build the scene, run the protocol. Shared by the CLI and the Table 2 campaign."""
from __future__ import annotations

from contextlib import nullcontext
from dataclasses import asdict, dataclass, field, make_dataclass
from pathlib import Path

from taichi_gcm.genesis.assembly import Assembly
from taichi_gcm.errors import InputError
from taichi_gcm.labtests import LAB_TESTS, lab_test
from taichi_gcm.errors import SettingError
from taichi_gcm.labtests import settings as run_settings
from taichi_gcm.materials import SET_ASSEMBLY, Material, parameter_set
from taichi_gcm.labtests.loading import LoadSettings
from taichi_gcm.runner.driver import Driver
from taichi_gcm.runner.run import run_lab_test
from taichi_gcm.labtests.bounds import study_error_bound
from taichi_gcm.rundir.provenance import call_repr, collect, resumed
from taichi_gcm.rundir.provenance import command as provenance_command
from taichi_gcm.rundir.lock import check_fresh, claim_fresh, locked
from taichi_gcm.runner.scene import SceneSettings, build_scene


def _load_settings(self) -> LoadSettings:
    """The loading settings of this request (LoadSettings, SI units)."""
    return LoadSettings(rate=self.rate, confinement=self.confinement_MPa * 1e6, stop_fraction=self.stop_fraction,
                        max_strain=self.max_strain, max_steps=self.max_steps, record_every=self.record_every,
                        membrane=self.membrane, rate_control=self.rate_control, iso_settle=self.iso_settle,
                        **(dict(max_rate_multiple=1e9) if self.allow_fast_rate else {}))


_TYPES = dict(number="float", count="int", choice="str", flag="bool", text="str")


def _request_class():
    """RunRequest from the record: ``test`` and every setting that goes "request" (labtests.settings)."""
    spec = [("test", "str")] + [(s.name, _TYPES[s.kind] + (" | None" if s.default is None else ""),
                                 field(default=s.default)) for s in run_settings.settings("request")]
    doc = ("A lab test by name and its settings (labtests.settings.SETTINGS, where 'request'): "
           + ", ".join(name for name, *_ in spec) + ". ``assembly`` None means the parameter set's own.")
    cls = make_dataclass("RunRequest", spec, frozen=True, namespace=dict(load_settings=_load_settings, __doc__=doc))
    cls.__module__ = __name__
    return cls


RunRequest = _request_class()


def resolve_material(params: str) -> Material:
    """A set name (GCM-A1...) or ``FILE.toml:SET`` from a parameter file."""
    if ":" in params and params.split(":", 1)[0].endswith(".toml"):
        from taichi_gcm.genesis.specimen import load_parameter_sets
        path, name = params.split(":", 1)
        sets = load_parameter_sets(path)
        if name not in sets:
            raise InputError(f"{path}: no parameter set {name!r}; it has {', '.join(sets)}")
        return sets[name]
    return parameter_set(params)


def default_assembly(test: str, params: str) -> str:
    """The named assembly of a test for a parameter set (the size the paper used for it)."""
    return lab_test(test).assembly_for(SET_ASSEMBLY.get(params.split(":")[-1], "coarse"))


def load_assembly(name: str) -> Assembly:
    """An assembly by specimen name, specimen .toml (genesis, cached) or .npz file."""
    if str(name).endswith(".npz"):
        if not Path(name).is_file():
            raise InputError(f"assembly file {name} does not exist")
        return Assembly.load(name)
    from taichi_gcm.genesis.pipeline import make_assembly
    from taichi_gcm.genesis.specimen import resolve_assembly_spec
    return make_assembly(resolve_assembly_spec(name))


CONFINEMENT_STRENGTH_RATIO = 10.0   # confinement above 10 x max(sigma_t, tau) of the bonds


@dataclass(frozen=True)
class CheckedRequest:
    """A RunRequest after validation: the material, the layout and the load settings,
    and the specimen (a SpecimenSpec, not generated yet) or assembly file."""

    request: RunRequest
    material: Material
    load: LoadSettings
    assembly_name: str
    geometry: dict | None          # known before genesis for named / .toml specimens


def check_request(req: RunRequest, checkpoint_every: int | None = None) -> CheckedRequest:
    """Validate every setting of a run before any work (no genesis, no Taichi): types,
    ranges, the parameter set or file, the layout, the specimen file, and the
    cross-checks (test against specimen shape, confinement against the bonds'
    strength, platen rate against the specimen size). Raises InputError."""
    from taichi_gcm.engine.layouts import parse_layout
    from taichi_gcm.runner.scene import TESTS
    if req.test not in TESTS:
        raise InputError(f"unknown test {req.test!r}; use one of {', '.join(TESTS)}")
    for s in run_settings.settings("request"):                  # each by its record: type and range
        s.validate(getattr(req, s.name))
    if req.confinement_MPa != 0 and not lab_test(req.test).membrane:
        # checked on the value as given: in Pa a subnormal one may flush to 0 (Taichi's CPU
        # kernels leave the x86 flush-to-zero mode on in the thread that launched them)
        confined = ", ".join(t.name for t in LAB_TESTS.values() if t.membrane)
        raise SettingError(f"a {{0}} is only applied in the {confined} test, not the {req.test} test "
                           f"(got {req.confinement_MPa:g} MPa)", "confinement_MPa")
    material = resolve_material(req.params)
    points = len(parse_layout(req.layout))
    if checkpoint_every is not None:
        run_settings.setting("checkpoint_every").validate(checkpoint_every)
        if checkpoint_every % req.record_every:
            raise SettingError(f"{{0}} {checkpoint_every} must be a multiple of {{1}} {req.record_every}: "
                               "checkpoints are taken where the solver synchronises", "checkpoint_every",
                               "record_every")
    load = req.load_settings()
    load.validate(req.test)
    load = load.resolved(req.test, material)       # the test's default rate and control, written out
    strength = max(material.sigma_t, material.tau)
    if load.confinement > CONFINEMENT_STRENGTH_RATIO * strength:
        raise SettingError(f"{{0}} {req.confinement_MPa:g} MPa is far above the strength scale of "
                         f"{material.name} (bond strengths sigma_t {material.sigma_t / 1e6:g}, tau "
                         f"{material.tau / 1e6:g} MPa): at most {CONFINEMENT_STRENGTH_RATIO * strength / 1e6:g} MPa",
                           "confinement_MPa")
    assembly_name = req.assembly or default_assembly(req.test, req.params)
    geometry, n_particles, n_bonds = assembly_size(assembly_name)
    want = lab_test(req.test).specimen
    if geometry["kind"] != want:
        raise InputError(f"the {req.test} test needs a {want} specimen; {assembly_name} is a {geometry['kind']}")
    load.validate(req.test, geometry)
    from taichi_gcm.engine.memory import check_scene_memory
    check_scene_memory(str(assembly_name), n_particles, n_bonds, points, bonds_estimated=not _is_npz(assembly_name))
    return CheckedRequest(req, material, load, str(assembly_name), geometry)


def check_snapshot_every(req: RunRequest, snapshot_every: int | None) -> None:
    """Snapshots are taken where the solver synchronises: every N loading steps, N a
    multiple of ``record_every`` (None or 0: no snapshots)."""
    if snapshot_every is None or snapshot_every == 0:
        return
    run_settings.setting("snapshot_every").validate(snapshot_every)
    if snapshot_every % req.record_every:
        raise SettingError(f"{{0}} {snapshot_every} must be a multiple of {{1}} {req.record_every}: "
                           "snapshots are taken where the solver synchronises", "snapshot_every", "record_every")


def _is_npz(name) -> bool:
    return str(name).endswith(".npz")


def assembly_size(name) -> tuple[dict, int, int]:
    """(geometry, particles, bonds) of a named specimen or specimen file (validated, no
    genesis; bonds estimated, ``memory.BONDS_PER_PARTICLE_BOUND`` per particle) or of an
    assembly .npz (read and validated: shapes, values, edges, geometry)."""
    if _is_npz(name):
        if not Path(name).is_file():
            raise InputError(f"assembly file {name} does not exist")
        assembly = Assembly.load(name)
        return assembly.geometry, assembly.n_particles, assembly.n_bonds
    from taichi_gcm.engine.memory import BONDS_PER_PARTICLE_BOUND
    from taichi_gcm.genesis.specimen import resolve_assembly_spec
    spec = resolve_assembly_spec(name)
    n = spec.particle_count()
    return spec.geometry, n, BONDS_PER_PARTICLE_BOUND * n


def assembly_geometry(name) -> dict | None:
    """The specimen geometry of a named specimen or specimen file (validated, no genesis);
    None for an assembly .npz (checked when it is read)."""
    if str(name).endswith(".npz"):
        if not Path(name).is_file():
            raise InputError(f"assembly file {name} does not exist")
        return None
    from taichi_gcm.genesis.specimen import resolve_assembly_spec
    return resolve_assembly_spec(name).geometry


def check_out_dir(out_dir) -> Path:
    """A run directory that can be written (existing directory or creatable path; see
    ``outpaths.out_problem``): InputError naming ``--out`` otherwise."""
    from taichi_gcm.rundir.paths import out_problem
    out = Path(out_dir)
    why = out_problem(out, "dir")
    if why is not None:
        raise InputError(f"--out {out}: {why}")
    return out


def check_run(req: RunRequest, out_dir, checkpoint_every: int | None = None, snapshot_every: int | None = None,
              overwrite: bool = False) -> CheckedRequest:
    """Every input of a run before genesis or Taichi: the request, the checkpoint and snapshot
    intervals, and a run directory that can be written and holds no run (unless ``overwrite``)."""
    checked = check_request(req, checkpoint_every)
    check_snapshot_every(req, snapshot_every)
    if out_dir is not None:
        check_out_dir(out_dir)
        check_fresh(out_dir, overwrite)                      # before genesis; again under the lock
    elif checkpoint_every or snapshot_every:
        raise InputError("checkpoints and snapshots need a run directory (--out)")
    return checked


def run_request(req: RunRequest, out_dir, progress: bool = False, checkpoint_every: int | None = None,
                snapshot_every: int | None = None, overwrite: bool = False, command=None,
                checked: CheckedRequest | None = None, run: dict | None = None) -> dict:
    """Validate, make (or load) the assembly, build the scene and run the protocol;
    ``checkpoint_every`` steps, write a checkpoint into ``out_dir/checkpoints``;
    ``snapshot_every`` loading steps, the particle state into ``out_dir/snapshots``.
    ``out_dir`` must not hold an earlier run unless ``overwrite`` (which removes it), and
    is locked while the run writes it (rundir). ``command``: what asked for the run, for
    result.json's provenance (default: the CLI's command line, or this call). ``checked``: what
    ``check_run`` returned for these arguments (the caller checked them already). ``run``: the
    values of the settings that are not the request's (arch, threads, render...), for result.json's
    ``settings`` (``settings_block``)."""
    if checked is None:
        checked = check_run(req, out_dir, checkpoint_every, snapshot_every, overwrite)
    assembly, scene_settings, scene, label = request_scene(req, checked)
    prov = collect(command or provenance_command(call_repr("taichi_gcm.runner.request.run_request", req)),
                   checked.material)
    block = settings_block(checked, dict(run or {}, progress=progress, checkpoint_every=checkpoint_every,
                                         snapshot_every=snapshot_every, overwrite=overwrite), prov)
    checkpointer = None
    if checkpoint_every:
        from taichi_gcm.rundir.checkpoint import CKPT_DIR, Checkpointer
        recipe = dict(test=req.test, request=asdict(req), material=asdict(checked.material),
                      scene=asdict(scene_settings), load=asdict(checked.load), label=label,
                      geometry=assembly.geometry, snapshot_every=snapshot_every or 0, provenance=prov,
                      settings=block)
        checkpointer = Checkpointer(Path(out_dir) / CKPT_DIR, checkpoint_every, recipe,
                                    dict(x=assembly.x, r=assembly.r, edges=assembly.edges))
    with claim_fresh(out_dir, overwrite, note=f"{req.test} run") if out_dir is not None else nullcontext():
        return run_lab_test(scene, checked.load, out_dir, label=label, progress=progress, checkpointer=checkpointer,
                            snapshot_every=snapshot_every or 0, provenance=prov,
                            extra=dict(study_bound(scene, checked.load, checked.assembly_name), settings=block))


def settings_block(checked: CheckedRequest, run: dict | None = None, provenance: dict | None = None) -> dict:
    """result.json's ``settings``: every setting's value as the run resolved it, by name
    (labtests.settings.SETTINGS): the request's with the test's defaults written out (assembly,
    rate, rate control, strain cap), the others from ``run`` (a setting not given: its default;
    threads not given: those Taichi ran with, from ``provenance``)."""
    req, load = checked.request, checked.load
    values = {s.name: getattr(req, s.name) for s in run_settings.settings("request")}
    values.update(assembly=checked.assembly_name, rate=load.rate, rate_control=load.rate_control,
                  max_strain=load.max_strain_for(req.test))
    run = run or {}
    for s in run_settings.SETTINGS:
        if s.where != "request":
            values[s.name] = run.get(s.name, s.api_value)
    if values.get("threads") is None and provenance:
        values["threads"] = provenance.get("threads")
    return {s.name: values.get(s.name) for s in run_settings.SETTINGS}


def request_scene(req: RunRequest, checked: CheckedRequest):
    """(assembly, scene settings, LabScene, label) of a checked request: the assembly made or
    loaded, the rate checked against its size, the scene built."""
    assembly = load_assembly(checked.assembly_name)
    checked.load.validate(req.test, assembly.geometry)
    scene_settings = SceneSettings(layout=req.layout, alpha=req.alpha, cracked_contact=req.cracked_contact,
                                   energy=bool(req.energy), contact_order=req.contact_order)
    scene = build_scene(req.test, assembly.x, assembly.r, assembly.edges, assembly.geometry, checked.material,
                        scene_settings)
    return assembly, scene_settings, scene, dict(params=checked.material.name, assembly=checked.assembly_name)


def study_bound(scene, load: LoadSettings, assembly_name: str | None) -> dict:
    """result.json's ``study_error_bound``: what the committed study found for the settings of
    this scene (its layout and damping) and load (its rate and rate control)."""
    m = scene.model
    return dict(study_error_bound=study_error_bound(scene.test, m.layout_name, m.alpha, load.rate_for(scene.lab),
                                                    assembly_name, rate_control=load.rate_control))


def check_resume_dir(run_dir) -> Path:
    """A run directory that can be resumed: it exists, has not finished, has checkpoints
    (``rundir.reader.list_checkpoints``)."""
    from taichi_gcm.rundir.formats import CHECKPOINT_DIR
    from taichi_gcm.rundir.reader import RESULT_FILE, list_checkpoints
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"{run_dir}: no such run directory")
    if (run_dir / RESULT_FILE).exists():
        raise InputError(f"{run_dir}: the run has finished (result.json exists); nothing to resume")
    if not list_checkpoints(run_dir):
        raise InputError(f"{run_dir}: no checkpoints in {run_dir / CHECKPOINT_DIR} (start runs with "
                         "--checkpoint-every N to be able to resume them)")
    return run_dir


def recorded_threads(run_dir) -> int | None:
    """The CPU threads the run in ``run_dir`` last ran with (its newest checkpoint's
    provenance: the last resume's, else the first segment's); None where not recorded
    (a GPU run, or a checkpoint written before provenance)."""
    from taichi_gcm.rundir.checkpoint import CKPT_DIR, CheckpointError, load_latest
    try:
        prov = load_latest(Path(run_dir) / CKPT_DIR, Driver.required_scalars())[0].meta["recipe"].get("provenance") or {}
    except (CheckpointError, KeyError, TypeError):
        return None                                     # resume_run says what is wrong with it
    segment = (prov.get("resumes") or [prov])[-1]
    threads = segment.get("threads")
    return int(threads) if isinstance(threads, int) and threads > 0 else None


STOP_RULES = ("stop_fraction", "max_strain", "max_steps")     # what a resume may change: where the run ends


def resume_run(run_dir, progress: bool = False, say=None, stop: dict | None = None) -> dict:
    """Continue a run from its newest intact checkpoint (``_resume_run``), holding the
    run directory's lock: refused while another process writes it."""
    check_resume_dir(run_dir)                            # a missing directory is not made by the lock
    with locked(run_dir, note="resume"):
        return _resume_run(run_dir, progress, say, stop)


def _resume_run(run_dir, progress: bool = False, say=None, stop: dict | None = None) -> dict:
    """Continue a run from the newest intact checkpoint in ``run_dir/checkpoints`` (an
    older one when the newest is truncated or corrupt). The continued run writes the
    same history.csv, cracks.csv and result.json (but wall time) as an uninterrupted
    one. ``say`` receives notes (which checkpoint, which were skipped and why).
    ``stop``: new values of the stop rules (``STOP_RULES``; e.g. stop at 90 % of the peak
    instead of 70 %): they change only where the run ends, never a step before it; the
    change is in resume.log and in result.json's load settings."""
    stop = {k: v for k, v in (stop or {}).items() if v is not None}
    if set(stop) - set(STOP_RULES):
        raise InputError(f"a resume may change only {', '.join(STOP_RULES)}, not {', '.join(set(stop) - set(STOP_RULES))}")
    try:
        run_settings.check(stop)
    except SettingError as exc:
        raise exc.prefixed(f"resume {run_dir}: ") from None
    from taichi_gcm.rundir.checkpoint import CKPT_DIR, CheckpointError, Checkpointer, check_model, clear, load_latest
    run_dir = check_resume_dir(run_dir)
    # read and check everything before the run directory is touched or a note printed:
    # a refused resume leaves history.csv, INTERRUPTED.txt and the checkpoints as they were
    ckpt, skipped = load_latest(run_dir / CKPT_DIR, Driver.required_scalars())     # each candidate validated completely
    try:
        r = ckpt.meta["recipe"]
        material = Material(**r["material"])
        # a checkpoint of before the contact order existed continues in the order it ran with
        settings = SceneSettings(**{"contact_order": "grid", **r["scene"]})
        changed = {k: (r["load"].get(k), v) for k, v in stop.items() if r["load"].get(k) != v}
        r["load"].update(stop)
        if r["load"].get("rate") is None:          # a recipe of before session 10: None was the paper's rate
            r["load"]["rate"] = lab_test(r["test"]).rate
        load = LoadSettings(**r["load"])
        load.validate(r["test"], r["geometry"])
        if ckpt.meta["solver"]["sync_every"] != load.record_every:
            raise CheckpointError(f"{ckpt.path}: written with sync_every {ckpt.meta['solver']['sync_every']}, "
                                  f"its load settings record every {load.record_every} steps")
        a = ckpt.arrays
        scene = build_scene(r["test"], a["assembly/x"], a["assembly/r"], a["assembly/edges"], r["geometry"],
                            material, settings)
        every = int(ckpt.meta["every"])
    except CheckpointError:
        raise
    except SettingError as exc:
        if stop:
            raise exc.prefixed(f"resume {run_dir}: ") from None
        raise CheckpointError(f"{ckpt.path}: {exc}") from None
    except InputError as exc:
        if stop:
            raise InputError(f"resume {run_dir}: {exc}") from None
        raise CheckpointError(f"{ckpt.path}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{ckpt.path}: incomplete checkpoint ({exc!r})") from None
    check_model(scene.model, ckpt)
    say = say or (lambda line: None)
    for why in skipped:
        say(f"skipped {why}")
    say(f"resuming from {ckpt.path.name} (step {ckpt.step})")
    clear(run_dir / CKPT_DIR, temporaries_only=True)
    checkpointer = Checkpointer(run_dir / CKPT_DIR, every, r, dict(x=a["assembly/x"], r=a["assembly/r"],
                                                                   edges=a["assembly/edges"]))
    for key, (old, new) in changed.items():
        say(f"stop rule {key}: {old} -> {new}")
    with open(run_dir / CKPT_DIR / "resume.log", "a") as fh:
        fh.write(f"resumed from {ckpt.path.name} (step {ckpt.step})"
                 + "".join(f"; skipped {why}" for why in skipped)
                 + "".join(f"; stop rule {k} {old} -> {new}" for k, (old, new) in changed.items()) + "\n")
    r["provenance"] = resumed(r.get("provenance"), provenance_command(call_repr("taichi_gcm.runner.request.resume_run",
                                                                                str(run_dir))), ckpt.step)
    extra = study_bound(scene, load, r["label"].get("assembly"))
    if isinstance(r.get("settings"), dict):         # a checkpoint of before the settings block has none
        extra["settings"] = dict(r["settings"], **stop, progress=progress)
    return run_lab_test(scene, load, run_dir, label=r["label"], progress=progress, checkpointer=checkpointer,
                        resume=ckpt, snapshot_every=int(r.get("snapshot_every", 0)), provenance=r["provenance"],
                        extra=extra)
