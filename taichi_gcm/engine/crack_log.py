"""The crack log of a run on the host side: growing the State's log before it overflows,
rebuilding the events that found no row from the point state, and the sorted event list.

The step kernel appends each crack (bond, point, mode, step, position, normal) to the
State's ``log`` through an atomic counter (FL_LOG_COUNT). At each synchronisation
``CrackLog.grow`` doubles the log once it is half full; where it overflowed within a chunk
the missing events are recovered from the points' crack steps (``approx`` set: position
and normal of the geometry at the synchronisation). The rebuilt events are part of the
run's state (stored by a checkpoint: ``Solver.reconstructed``)."""
from __future__ import annotations

import numpy as np

from taichi_gcm.engine import columns
from taichi_gcm.engine.model import Model, State
from taichi_gcm.engine.readouts import point_positions

CRACK_DTYPE = np.dtype([("bond", np.int32), ("point", np.int32), ("mode", np.int32), ("step", np.int32),
                        ("x", np.float64, 3), ("n", np.float64, 3), ("approx", np.bool_)])


class CrackLog:
    """The crack events of a run: the State's log plus the events rebuilt after an overflow."""

    def __init__(self, model: Model, reconstructed: np.ndarray | None = None):
        self.model = model
        self.reconstructed = np.zeros(0, CRACK_DTYPE) if reconstructed is None else \
            np.array(reconstructed, CRACK_DTYPE)

    def grow(self, state: State, flags: np.ndarray) -> None:
        """At a synchronisation (``flags`` just read): recover the events the log had no row
        for, and double the log where it is over half full (up to one row per bond point)."""
        st = state
        cap = st.nd["log"].shape[0]
        count = int(flags[columns.FL_LOG_COUNT])
        limit = max(self.model.n_bonds * self.model.n_points, 1)
        if count > cap:                      # events were not stored: rebuild them from point state
            self.reconstruct(state, cap)
            kept = int(st.nd["flags"].to_numpy()[columns.FL_LOG_COUNT])
        else:
            kept = count
        if count > cap // 2 and cap < limit:
            new_cap = int(min(max(2 * count, 2 * cap), limit))
            st.alloc_log(new_cap, keep=kept)

    def reconstruct(self, state: State, cap: int) -> None:
        """Events beyond the log's capacity: recover them from point_crack_step, with
        the position and normal of the current geometry (flagged ``approx``).

        Deterministic: which events of the step that overflowed the log won a slot depends
        on thread timing, so every event from that step on is taken from the point state
        (the log keeps only the earlier steps, which all found a slot)."""
        st = state
        log = st.nd["log"].to_numpy()
        done = set(map(tuple, self.reconstructed[["bond", "point"]].tolist()))
        logged = set(map(tuple, log[:cap, :2].astype(int).tolist()))
        pint = st.numpy("point_int")[: self.model.n_bonds]
        step, mode = pint[..., columns.PI_STEP], pint[..., columns.PI_STATE]
        e, j = np.nonzero(step >= 0)
        missing = np.array([(int(a), int(b)) not in logged and (int(a), int(b)) not in done
                            for a, b in zip(e, j)], bool)
        if not missing.any():
            return
        first = int(step[e[missing], j[missing]].min())              # the step that overflowed
        kept = log[:cap][log[:cap, 3] < first]
        log[: len(kept)] = kept
        st.nd["log"].from_numpy(log)
        take = np.array([step[a, b] >= first and (int(a), int(b)) not in done for a, b in zip(e, j)], bool)
        e, j = e[take], j[take]
        xj, n = point_positions(self.model, state)
        rec = np.zeros(len(e), CRACK_DTYPE)
        rec["bond"], rec["point"], rec["mode"], rec["step"] = e, j, mode[e, j], step[e, j]
        rec["x"], rec["n"], rec["approx"] = xj[e, j], n[e], True
        self.reconstructed = np.concatenate([self.reconstructed, rec])
        flags = st.nd["flags"].to_numpy()
        flags[columns.FL_LOG_COUNT] = len(kept)
        flags[columns.FL_LOG_OVERFLOW] = 0
        st.nd["flags"].from_numpy(flags)

    def cracks(self, state: State) -> np.ndarray:
        """Every crack so far, a structured array sorted by (step, bond, point)."""
        flags = state.nd["flags"].to_numpy()
        count = min(int(flags[columns.FL_LOG_COUNT]), state.nd["log"].shape[0])
        log = state.nd["log"].to_numpy()[:count]
        rec = np.zeros(count, CRACK_DTYPE)
        for c, name in enumerate(("bond", "point", "mode", "step")):
            rec[name] = log[:, c]
        rec["x"], rec["n"] = log[:, 4:7], log[:, 7:10]
        rec = np.concatenate([rec, self.reconstructed])
        return rec[np.lexsort((rec["point"], rec["bond"], rec["step"]))]
