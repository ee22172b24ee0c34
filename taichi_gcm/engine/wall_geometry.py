"""The host's changes to the walls between steps (``Solver.set_wall_geometry``): walls moved
within their planes, panels resized, servo travel limits changed, and what that means for
the wall lists.

The solver keeps its own copy of the Model's ``wall_const`` (the Model stays as built);
``WallGeometry`` writes it and remembers which walls the host sets (``followed``) and the
panel extents their lists were last built for (``reach``): a followed panel's list is built
for its extent grown by ``WALL_GROWTH`` skins, so it may grow that much before the lists must
be rebuilt; one that shrinks keeps its list (a superset)."""
from __future__ import annotations

import numpy as np
import taichi as ti

from taichi_gcm.engine import columns
from taichi_gcm.engine.model import State, to_nd
from taichi_gcm.errors import InputError

EXTENT = [columns.WC_HALF1, columns.WC_HALF2]   # wall_const columns of a panel's half extents
WALL_GROWTH = 0.5   # skins a resized panel may grow past its extent at the last list build


class WallGeometry:
    """The walls' host-set geometry in ``arrays`` (the solver's view of the Model's arrays,
    whose ``wall_const`` it replaces when it changes)."""

    def __init__(self, arrays: dict, n_walls: int):
        self.arrays = arrays
        self.followed = np.zeros(n_walls, bool)   # walls whose position or extents the host sets
        self.reach = None                          # (W, 2) extents the lists were built for

    def extents(self) -> np.ndarray:
        """Half extents (W, 2) [m] of the walls' panels along e1, e2 (<= 0: unbounded)."""
        return self.arrays["wall_const"].to_numpy()[:, EXTENT]

    def list_constants(self, skin: float):
        """The wall constants to build the wall lists with: the current ones, with the
        followed panels' extents grown by WALL_GROWTH skins (recorded as ``reach``)."""
        wall_const = self.arrays["wall_const"]
        if not self.followed.any():
            return wall_const
        host = wall_const.to_numpy()
        ext = host[:, EXTENT]
        grow = self.followed[:, None] & (ext > 0)
        ext[grow] += WALL_GROWTH * skin
        host[:, EXTENT] = ext
        self.reach = ext.copy()
        return to_nd(host, ti.f64)

    def apply(self, state: State, walls, positions, half1, half2, vmax, skin: float) -> bool:
        """Set walls ``walls``' reference points (State ``wall``, W_X), half extents and servo
        travel limits (``Solver.set_wall_geometry``); returns whether the lists must be rebuilt:
        a panel grew past the extent its list was built for, or a wall is now more than half
        the skin from where it was at the last rebuild (W_XREF, the step kernel's own rule)."""
        if self.reach is None:                    # lists built for the Model's extents
            self.reach = self.extents()
        self.followed[walls] = True
        host = self.arrays["wall_const"].to_numpy()
        for col, value in ((columns.WC_HALF1, half1), (columns.WC_HALF2, half2), (columns.WC_VMAX, vmax)):
            if value is not None:
                host[walls, col] = value
        if half1 is not None or half2 is not None or vmax is not None:
            self.arrays["wall_const"] = to_nd(host, ti.f64)       # the Model's array is never written
        data = state.nd["wall"].to_numpy()
        if positions is not None:
            data[walls, columns.W_X] = positions
            state.nd["wall"].from_numpy(data)
        ext, reach = host[walls][:, EXTENT], self.reach[walls]
        grew = np.any((reach > 0) & ((ext <= 0) | (ext > reach)))
        moved = np.linalg.norm(data[walls, columns.W_X] - data[walls, columns.W_XREF], axis=1).max(initial=0.0)
        return bool(grew or moved > 0.5 * skin)

    def stored(self) -> dict:
        """What the host changed, to store with the State in a checkpoint ({} when nothing
        was set): wall_const (W, COLS), wall_followed (W,), wall_reach (W, 2)."""
        if not self.followed.any():
            return {}
        return dict(wall_const=self.arrays["wall_const"].to_numpy(),
                    wall_followed=self.followed.copy(), wall_reach=np.array(self.reach))

    def restore(self, walls: dict, model_shape: tuple) -> None:
        """Take back what ``stored`` gave (the Model's ``wall_const`` has ``model_shape``)."""
        const = np.asarray(walls["wall_const"], np.float64)
        if const.shape != tuple(model_shape):
            raise InputError(f"stored wall constants of shape {const.shape}, the Model has "
                             f"{tuple(model_shape)}")
        self.arrays["wall_const"] = to_nd(const, ti.f64)
        self.followed = np.asarray(walls["wall_followed"], bool).copy()
        self.reach = np.asarray(walls["wall_reach"], np.float64).copy()
