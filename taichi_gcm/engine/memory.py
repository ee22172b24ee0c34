"""Memory of a scene, measured: bytes per particle, per bond and per bond point; and the
estimate that refuses a scene too large for this machine before anything is allocated.

``verification.memory.memory_layout`` fits the bytes of every allocated array
(``Model.memory_bytes`` + ``State.memory_bytes``) of cube scenes of three sizes and three
layouts; reported by ``taichi-gcm stability`` and docs/stability.md; ``declared_layout`` gives
the same numbers from the schema's declarations. ``check_scene_memory`` compares
``scene_bytes_estimate`` (the fitted bytes, stated below as constants, times HOST_FACTOR)
with the memory available (docs/reliability.md).
"""
from __future__ import annotations

import os

from taichi_gcm.engine import schema
from taichi_gcm.engine.features import Features
from taichi_gcm.errors import InputError


# Bytes of the engine's arrays, as memory_layout() measures them (tests/test_bad_input.py
# checks that none is below the measurement).
BYTES_PER_PARTICLE = 168
BYTES_PER_BOND = 216
BYTES_PER_BOND_POINT = 32
# unbonded-contact and wall candidate lists and the crack log: their capacities follow the
# run; the tiny uniaxial run holds ~420 B per particle of them
BYTES_PER_PARTICLE_LISTS = 512
# the Model's host copies, the builder's temporaries, history, checkpoint and result buffers
HOST_FACTOR = 3.0
# bonds per particle before genesis has made them: Delaunay edges after the sliver
# filter are 5.7 (tiny) to 6.2 (small) per particle; a random 3-D Delaunay graph has ~7.8
BONDS_PER_PARTICLE_BOUND = 8


def scene_bytes_estimate(n_particles: int, n_bonds: int, points_per_bond: int) -> int:
    """Bytes a scene of this size needs, host and device together (an upper estimate)."""
    engine = ((BYTES_PER_PARTICLE + BYTES_PER_PARTICLE_LISTS) * n_particles + BYTES_PER_BOND * n_bonds
              + BYTES_PER_BOND_POINT * n_bonds * points_per_bond)
    return int(HOST_FACTOR * engine)


def available_bytes() -> int | None:
    """Memory available to a new allocation [bytes]: ``MemAvailable`` of /proc/meminfo,
    else free physical pages (``os.sysconf``); None where neither says."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):
        return None


def check_scene_memory(what: str, n_particles: int, n_bonds: int, points_per_bond: int,
                       bonds_estimated: bool = False) -> int:
    """Refuse (InputError) a scene whose estimate exceeds the memory available; returns
    the estimate [bytes]. ``what`` names the specimen or file in the message."""
    need = scene_bytes_estimate(n_particles, n_bonds, points_per_bond)
    have = available_bytes()
    if have is not None and need > have:
        bonds = f"about {n_bonds:,}" if bonds_estimated else f"{n_bonds:,}"
        raise InputError(f"{what}: a scene of {n_particles:,} particles and {bonds} bonds x {points_per_bond} "
                         f"points needs about {need / 2**30:.3g} GiB (estimate), more than the "
                         f"{have / 2**30:.3g} GiB of memory available; use a coarser specimen or fewer points")
    return need


# the arrays of the fit: every one but the run-sized crack log and the contact and wall lists
FIT_ARRAYS = tuple(a.name for a in schema.ARRAYS if a.name not in
                   ("log", "contact_pair", "contact_vec", "contact_start", "contact_csr", "wall_lists"))


def declared_layout(features=Features(bonds=True)) -> dict:
    """Bytes per particle, bond, bond point and layout point as schema.py declares them
    (the coefficients of its shapes; ``memory_layout`` measures the same numbers)."""
    def total(N, M, P):
        return sum(schema.nbytes(k, dict(N=N, M=M, P=P, W=1), features) for k in FIT_ARRAYS)
    base = total(0, 0, 0)
    per_particle, per_bond, per_layout_point = total(1, 0, 0) - base, total(0, 1, 0) - base, total(0, 0, 1) - base
    return dict(per_particle=per_particle, per_bond=per_bond, per_layout_point=per_layout_point,
                per_bond_point=total(0, 1, 1) - base - per_bond - per_layout_point)
