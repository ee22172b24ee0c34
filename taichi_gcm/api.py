"""One call that runs a lab test from a script or a notebook, and its result object.

    import taichi_gcm
    res = taichi_gcm.run_test("uniaxial", assembly="tiny", params="GCM-A1", out="runs/demo")
    res.E_GPa, res.nu, res.peak_MPa, res.strain_at_peak, res.cracks_tension, res.cracks_shear
    strain, stress_MPa = res.stress_strain()
    res.history["axial_stress_MPa"]          # every history.csv column as a NumPy array
    res.crack_maps                           # (crack_map.png, crack_map_peak.png)

``run_test`` makes exactly the run of ``taichi-gcm run`` (the CLI calls ``run_in_dir``
below, as ``run_test`` does): the same checks before any work, the same run directory
(``result.json``, ``history.csv``, ``cracks.csv``, ``particles.npz``, crack maps,
optional ``snapshots/`` and ``checkpoints/``). ``load_result(run_dir)`` reads a finished
run directory back into the same ``LabResult``.

Bad input raises ``taichi_gcm.InputError`` (never ``sys.exit``); a failed run another
``GcmError``. Importing this module is light: the engine (Taichi) is imported by the
calls that run something.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from taichi_gcm.errors import InputError

# history.csv columns holding whole numbers (the rest are floats)
_INT_COLUMNS = ("step", "cracks_tension", "cracks_shear")
CRACK_MAPS = ("crack_map.png", "crack_map_peak.png")


def default_run_dir(test: str, params: str) -> Path:
    """The run directory of ``taichi-gcm run`` without ``--out``: runs/<test>-<params>."""
    return Path("runs") / f"{test}-{params}"


def run_in_dir(request, out, **run) -> dict:
    """Check every input of ``request`` (a runner.request.RunRequest) before Taichi or genesis,
    initialise Taichi, run it into the run directory ``out``; return the result dict.
    The one implementation behind ``taichi-gcm run`` and ``run_test`` (crack maps are
    drawn by the caller, ``write_crack_maps``). ``run``: the settings that are not the
    request's (labtests.settings: arch, threads, progress, checkpoint_every, snapshot_every,
    overwrite; render, drawn by the caller, is recorded only), by name, defaults ``run_test``'s.
    ``out`` holding an earlier run is refused unless ``overwrite``; it is locked from here to
    the end of the run (rundir)."""
    from taichi_gcm.labtests.settings import run_values
    from taichi_gcm.runner.request import check_run, run_request
    from taichi_gcm.rundir.lock import locked
    v = run_values(run)
    checked = check_run(request, out, v["checkpoint_every"], v["snapshot_every"], v["overwrite"])
    with locked(out, note=f"{request.test} run"):              # a second writer is refused before Taichi starts
        from taichi_gcm.engine.backend import init
        init(arch=v["arch"], threads=v["threads"])
        return run_request(request, out, progress=v["progress"], checkpoint_every=v["checkpoint_every"],
                           snapshot_every=v["snapshot_every"], overwrite=v["overwrite"], checked=checked, run=v)


def write_crack_maps(run_dir) -> tuple[Path, ...]:
    """``crack_map.png`` (every crack) and ``crack_map_peak.png`` (up to the peak: the
    pattern the specimen failed with) in ``run_dir``. Needs the render layer."""
    from taichi_gcm.render import render_crack_map
    run_dir = Path(run_dir)
    return (render_crack_map(run_dir, run_dir / CRACK_MAPS[0]),
            render_crack_map(run_dir, run_dir / CRACK_MAPS[1], until="peak"))


_POSITIONAL = ("assembly", "params")       # run_test(test, assembly, params, out) as in version 0.2.0


def run_test(test: str, assembly=None, params=None, out=None, **settings) -> "LabResult":
    from taichi_gcm.labtests import settings as run_settings
    from taichi_gcm.runner.request import RunRequest
    if params is None:
        params = run_settings.setting("params").default
    known = [s.name for s in run_settings.SETTINGS if s.name not in _POSITIONAL]
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise InputError(f"run_test: unknown option(s) {', '.join(unknown)}; the options are "
                         f"{', '.join(known)}")
    if not isinstance(test, str):
        raise InputError(f"run_test: test must be uniaxial, triaxial or brazilian, got {test!r}")
    if assembly is not None and not isinstance(assembly, (str, Path)):
        raise InputError(f"run_test: assembly must be a name or a file path, got {assembly!r}")
    if out is not None and not isinstance(out, (str, Path)):
        raise InputError(f"run_test: out must be a directory path, got {out!r}")
    if out is not None and not str(out).strip():             # Path("") is ".": never the current directory
        raise InputError("run_test: out is empty: give a directory")
    request = RunRequest(test=test, params=params, assembly=None if assembly is None else str(assembly),
                         **{k: v for k, v in settings.items() if run_settings.setting(k).where == "request"})
    run = {k: v for k, v in settings.items() if run_settings.setting(k).where != "request"}
    run_dir = Path(out) if out is not None else default_run_dir(test, params)
    run_in_dir(request, run_dir, **run)
    if run.get("render", run_settings.setting("render").api_value):
        write_crack_maps(run_dir)
    return load_result(run_dir)


_RUN_TEST_HEAD = """Run a lab test and return its ``LabResult``; the run ``taichi-gcm run`` makes.

    test     : "uniaxial", "triaxial" or "brazilian"
    out      : run directory (default runs/<test>-<params>, as the CLI)

    The settings (keywords; ``assembly`` and ``params`` may also be given by position, after
    ``test``), each with its unit and default (taichi_gcm.labtests.settings, the CLI's flags):

"""
_RUN_TEST_TAIL = """
    Raises InputError for bad input (before any work), naming the setting (``max_steps must be
    a whole number >= 1, got -3``), another GcmError if the run fails.
    """


def run_test_doc(table=None) -> str:
    """``run_test``'s docstring: its settings section from the record (labtests.settings)."""
    import textwrap
    from taichi_gcm.labtests import settings as run_settings
    lines = []
    for s in run_settings.settings(table=table):
        lines += textwrap.wrap(f"{s.name} : {run_settings.describe(s, api=True)}", 96, initial_indent="    ",
                               subsequent_indent="        ")
    return _RUN_TEST_HEAD + "\n".join(lines) + "\n" + _RUN_TEST_TAIL


def run_test_signature(table=None):
    """``run_test``'s signature: test, assembly, params, out, then every other setting by keyword."""
    import inspect
    from taichi_gcm.labtests import settings as run_settings
    P = inspect.Parameter
    params = [P("test", P.POSITIONAL_OR_KEYWORD, annotation=str)]
    by = {s.name: s for s in run_settings.settings(table=table)}
    params += [P(n, P.POSITIONAL_OR_KEYWORD, default=by[n].api_value) for n in _POSITIONAL]
    params.append(P("out", P.POSITIONAL_OR_KEYWORD, default=None))
    params += [P(s.name, P.KEYWORD_ONLY, default=s.api_value) for s in by.values() if s.name not in _POSITIONAL]
    return inspect.Signature(params, return_annotation="LabResult")


run_test.__doc__ = run_test_doc()
run_test.__signature__ = run_test_signature()


@dataclass(frozen=True, eq=False)
class LabResult:
    """A finished lab test: its measurements, history and run directory.

    E_GPa, nu     : Young's modulus [GPa] and Poisson's ratio at 50 % of the peak (None
                    for a Brazilian test, or where the history cannot give them)
    peak_MPa      : peak axial stress (Brazilian: the tensile strength sigma_t) [MPa]
    strain_at_peak: axial strain at the peak (Brazilian: platen displacement / D) [-]
    sigma_t_MPa   : Brazilian tensile strength [MPa] (None for the other tests)
    cracks_tension, cracks_shear : cracked bond points by mode at the end
    steps, status : steps run, why the run stopped ("post-peak", "strain cap", "step cap")
    history       : history.csv, one (S,) NumPy array per column (step and crack counts
                    int64, the rest float64): step, axial_strain, lateral_strain,
                    volumetric_strain, axial_stress_MPa, confinement_MPa, cracks_tension,
                    cracks_shear, platen_disp_m, load_N
    run_dir       : the run directory
    result        : the whole result.json
    crack_maps    : the crack map PNGs present in run_dir (crack_map.png, crack_map_peak.png)
    """

    test: str
    params: str | None
    assembly: str | None
    E_GPa: float | None
    nu: float | None
    peak_MPa: float | None
    strain_at_peak: float | None
    sigma_t_MPa: float | None
    cracks_tension: int
    cracks_shear: int
    steps: int
    status: str
    run_dir: Path
    history: dict = field(repr=False)
    result: dict = field(repr=False)
    crack_maps: tuple = field(default=(), repr=False)

    @property
    def cracks(self) -> int:
        """All cracked bond points."""
        return self.cracks_tension + self.cracks_shear

    def stress_strain(self) -> tuple[np.ndarray, np.ndarray]:
        """(axial strain [-], axial stress [MPa]), each (S,), compression positive."""
        return self.history["axial_strain"], self.history["axial_stress_MPa"]

    def crack_map(self, out_png=None, view: str = "iso", until=None, size=(1200, 900)) -> Path:
        """Render a crack map (taichi_gcm.render.render_crack_map; ``until`` None, "peak" or
        a step) to ``out_png`` (default run_dir/crack_<view>.png, crack_<view>_peak.png,
        crack_<view>_step<STEP>.png, the names of ``taichi-gcm render``)."""
        from taichi_gcm.render import render_crack_map
        suffix = "" if until is None else "_peak" if until == "peak" else f"_step{until}"
        out_png = self.run_dir / f"crack_{view}{suffix}.png" if out_png is None else out_png
        return render_crack_map(self.run_dir, out_png, view=view, size=size, until=until)

    def plot_stress_strain(self, out_png=None) -> Path:
        """The stress-strain PNG (axial, lateral, volumetric strain; peak marked) to
        ``out_png`` (default run_dir/stress_strain.png)."""
        from taichi_gcm.render import plot_stress_strain
        from taichi_gcm.rundir.reader import read_history
        out_png = self.run_dir / "stress_strain.png" if out_png is None else Path(out_png)
        return plot_stress_strain(read_history(self.run_dir), out_png,
                                  title=f"{self.test} {self.params} on {self.assembly}")

    def write_vtk(self, out_dir=None) -> Path:
        """ParaView files of the final state and every snapshot, with the crack points;
        returns the .pvd (taichi_gcm.render.write_vtk)."""
        from taichi_gcm.render import write_vtk
        return write_vtk(self.run_dir, out_dir)

    def summary(self) -> str:
        """One line: the measurements of the run."""
        def num(v, fmt):
            return "-" if v is None else format(v, fmt)
        main = (f"sigma_t {num(self.sigma_t_MPa, '.4g')} MPa" if self.sigma_t_MPa is not None else
                f"E {num(self.E_GPa, '.4g')} GPa, nu {num(self.nu, '.3g')}, peak {num(self.peak_MPa, '.4g')} MPa")
        return (f"{self.test} {self.params} on {self.assembly}: {main} at strain {num(self.strain_at_peak, '.4g')}, "
                f"cracks {self.cracks_tension} tension / {self.cracks_shear} shear, {self.steps} steps "
                f"({self.status})")


def load_history(run_dir) -> dict:
    """``history.csv`` of ``run_dir`` as a dict of (S,) arrays keyed by its header's columns
    (``rundir.reader.read_history``), the whole-number columns as int64."""
    from taichi_gcm.rundir.reader import read_history
    return {name: values.astype(np.int64) if name in _INT_COLUMNS else values
            for name, values in read_history(run_dir).items()}


def load_result(run_dir) -> LabResult:
    """The ``LabResult`` of a finished run directory (its result.json and history.csv).
    Raises InputError when ``run_dir`` is no finished run."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(f"{run_dir}: no such run directory")
    from taichi_gcm.rundir.reader import read_result
    if not (run_dir / "result.json").is_file():
        why = ("the run was interrupted (INTERRUPTED.txt)" if (run_dir / "INTERRUPTED.txt").exists()
               else "the run has not finished, or this is no run directory")
        raise InputError(f"{run_dir}: no result.json: {why}")
    result = read_result(run_dir)
    history = load_history(run_dir)

    def get(key, kind=float):
        value = result.get(key)
        return None if value is None else kind(value)

    return LabResult(test=result["test"], params=result.get("params"), assembly=result.get("assembly"),
                     E_GPa=get("E_GPa"), nu=get("nu"), peak_MPa=get("peak_MPa"),
                     strain_at_peak=get("strain_at_peak"), sigma_t_MPa=get("sigma_t_MPa"),
                     cracks_tension=int(result.get("cracks_tension", 0)),
                     cracks_shear=int(result.get("cracks_shear", 0)), steps=int(result.get("steps", 0)),
                     status=str(result.get("status")), run_dir=run_dir, history=history, result=result,
                     crack_maps=tuple(run_dir / name for name in CRACK_MAPS if (run_dir / name).is_file()))
