"""``taichi-gcm genesis``: make (or load from the cache) an assembly and print its statistics."""
from __future__ import annotations

from dataclasses import replace

from taichi_gcm.errors import InputError
from taichi_gcm.genesis.assembly import Assembly
from taichi_gcm.genesis.pipeline import format_stats, genesis_stats, make_assembly
from taichi_gcm.genesis.specimen import resolve_assembly_spec
from taichi_gcm.rundir.paths import out_problem


def add_arguments(gen) -> None:
    gen.add_argument("assembly", nargs="?", default="coarse")
    gen.add_argument("--seed", type=int, default=None)
    gen.add_argument("--no-cache", action="store_true")
    gen.add_argument("--out", default=None)


def run(args=None, seed: int | None = None, no_cache: bool = False, out: str | None = None, *,
        assembly: str | None = None) -> int:
    """``taichi-gcm genesis``: make (or load) an assembly and print its statistics.

    ``assembly`` is a specimen name, a specimen .toml file, or an assembly .npz file
    (taichi-gcm or YADE peer). ``seed`` overrides the file's seed. InputError propagates
    (the CLI maps it to exit code 2). Returns 0. ``args``: the parsed ``genesis`` flags, or
    the assembly's name (``run("tiny", seed=None, ...)``).
    """
    if args is not None and not isinstance(args, str):
        assembly, seed, no_cache, out = args.assembly, args.seed, args.no_cache, args.out
    elif args is not None:
        assembly = args
    if out:                                          # before genesis, which may take minutes
        why = out_problem(out, "file") or (None if str(out).endswith(".npz") else
                                           "must name a .npz file (an assembly is read back by its suffix)")
        if why is not None:
            raise InputError(f"--out {out}: {why}")
    if str(assembly).endswith(".npz"):
        if seed is not None:
            raise InputError(f"--seed does not apply to an existing assembly file ({assembly})")
        result = Assembly.load(assembly)
        print(f"assembly file {assembly}")
    else:
        spec = resolve_assembly_spec(assembly)
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
                raise InputError(f"--seed must be an integer in [0, 2^32), got {seed!r}")
            spec = replace(spec, seed=seed)
        result = make_assembly(spec, use_cache=not no_cache, log=print)
    print(format_stats(genesis_stats(result), result.meta))
    if out:
        print(f"wrote {result.save(out)}")
    return 0
