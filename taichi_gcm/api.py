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

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from taichi_gcm.errors import InputError

# history.csv columns holding whole numbers (the rest are floats)
_INT_COLUMNS = ("step", "cracks_tension", "cracks_shear")
CRACK_MAPS = ("crack_map.png", "crack_map_peak.png")


def default_run_dir(test: str, params: str) -> Path:
    """The run directory of ``taichi-gcm run`` without ``--out``: runs/<test>-<params>."""
    return Path("runs") / f"{test}-{params}"


def run_in_dir(request, out, *, arch: str = "cpu", threads: int | None = None, progress: bool = False,
               checkpoint_every: int | None = None, snapshot_every: int | None = None,
               overwrite: bool = False) -> dict:
    """Check every input of ``request`` (a labtests.request.RunRequest) before Taichi or genesis,
    initialise Taichi, run it into the run directory ``out``; return the result dict.
    The one implementation behind ``taichi-gcm run`` and ``run_test`` (crack maps are
    drawn by the caller, ``write_crack_maps``). ``out`` holding an earlier run is
    refused unless ``overwrite``; it is locked from here to the end of the run (rundir)."""
    from taichi_gcm.runner.request import check_run, run_request
    from taichi_gcm.rundir.lock import locked
    checked = check_run(request, out, checkpoint_every, snapshot_every, overwrite)
    with locked(out, note=f"{request.test} run"):              # a second writer is refused before Taichi starts
        from taichi_gcm.engine.backend import init
        init(arch=arch, threads=threads)
        return run_request(request, out, progress=progress, checkpoint_every=checkpoint_every,
                           snapshot_every=snapshot_every, overwrite=overwrite, checked=checked)


def write_crack_maps(run_dir) -> tuple[Path, ...]:
    """``crack_map.png`` (every crack) and ``crack_map_peak.png`` (up to the peak: the
    pattern the specimen failed with) in ``run_dir``. Needs the render layer."""
    from taichi_gcm.render import render_crack_map
    run_dir = Path(run_dir)
    return (render_crack_map(run_dir, run_dir / CRACK_MAPS[0]),
            render_crack_map(run_dir, run_dir / CRACK_MAPS[1], until="peak"))


def run_test(test: str, assembly: str | None = None, params: str = "GCM-A1", out=None, *,
             arch: str = "cpu", threads: int | None = None, progress: bool = False, render: bool = True,
             checkpoint_every: int | None = None, snapshot_every: int | None = None, overwrite: bool = False,
             **options) -> "LabResult":
    """Run a lab test and return its ``LabResult``; the run ``taichi-gcm run`` makes.

    test     : "uniaxial", "triaxial" or "brazilian"
    assembly : specimen name (tiny, small, coarse, fine, tiny-disc, brazilian-coarse...),
               a specimen .toml or an assembly .npz; None: the parameter set's own
    params   : parameter set (GCM-A1, A2, A3, B1, B2) or "FILE.toml:SET"
    out      : run directory (default runs/<test>-<params>, as the CLI)
    arch, threads : Taichi backend ("cpu", "cuda", "gpu") and CPU threads; Taichi is
               initialised on the first call (a later call with another arch re-initialises it)
    progress : a progress bar on a terminal, plain lines elsewhere (run.log either way)
    overwrite: replace a run already in ``out`` (refused otherwise)
    render   : draw crack_map.png and crack_map_peak.png (the CLI's default; --no-render)
    checkpoint_every : write a checkpoint every N steps (resume with ``taichi-gcm resume``)
    snapshot_every   : save the particle state every N loading steps to
               ``out/snapshots/step_XXXXXXXX.npz`` (for ``taichi-gcm render --vtk``); a
               multiple of ``record_every``
    options  : the run settings of the CLI, by their RunRequest names --
               confinement_MPa (triaxial, MPa), layout ("gcm5", "pcm", "rings(N,M)"),
               rate (m per step), alpha, stop_fraction, max_strain, max_steps,
               record_every, allow_fast_rate

    Raises InputError for bad input (before any work), another GcmError if the run fails.
    """
    from taichi_gcm.runner.request import RunRequest
    known = [f.name for f in fields(RunRequest) if f.name not in ("test", "params", "assembly")]
    unknown = sorted(set(options) - set(known))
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
                         **options)
    run_dir = Path(out) if out is not None else default_run_dir(test, params)
    run_in_dir(request, run_dir, arch=arch, threads=threads, progress=progress,
               checkpoint_every=checkpoint_every, snapshot_every=snapshot_every, overwrite=overwrite)
    if render:
        write_crack_maps(run_dir)
    return load_result(run_dir)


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
