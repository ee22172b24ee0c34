"""The stability cases: stiff and extreme cases in quasi-static and dynamic mode (issue 6).

Each case either runs stably and gives the correct answer, checked against a closed
form or an invariant, or stops at once with a clear error (``InputError`` before
stepping, ``BlowUpError`` at run time) whose message says what is wrong. Every run has
a step cap, so nothing can hang. The checks:

* ``moduli``          E_c 1e6..1e13 Pa: a pair under a dead load settles to the closed-form
                      small-strain solution ``u = K^-1 P`` (K: the bond's 6x6 stiffness).
* ``radius_ratio``    a 1:10 chain (springs in series) and a 1:10 cluster (equilibrium,
                      reactions = load, Clapeyron ``P.u = 2 E_el``).
* ``near_coincident`` d0 = 1e-3 Rb: ``u = K^-1 P``; crushed through -> BlowUpError;
                      d0 = 1e-7 Rb -> InputError.
* ``long_edges``      d0 = 3 (R_A + R_B): ``u = K^-1 P``; a cube with long bonds: Clapeyron.
* ``confinement``     200 MPa through six servo walls: every wall within 2% of target.
* ``zero_damping``    alpha = 0: the undamped oscillation stays inside the closed-form
                      envelope of the centred-difference scheme and averages to ``K^-1 P``.
* ``fast_rate``       100x the default platen rate: stable, and once held the stress settles
                      to the slow-rate stress at the same strain (within 1%).
* ``unbonded``        a particle with no bonds flies exactly straight and leaves the specimen
                      bit-for-bit unchanged; an applied force on it in quasi-static mode ->
                      BlowUpError.
* ``fragments``       dynamic: an exploding weak cube breaks into free fragments with linear
                      momentum conserved and no energy created; quasi-static: a bar pulled
                      apart carries no tension once broken.
* ``critical_step``   dynamic: a pair at 0.98 and 1.02 of its exact critical step (2/omega_max
                      from K and the masses): bounded below, BlowUpError above.

Each ``case_*(mode, size)`` returns result rows; ``CASES`` names them. The cases live by
concept in ``statics``, ``loading`` and ``dynamics`` (shared
pieces in ``common``); the suite that runs and reports them is ``taichi_gcm.verification.suite``.
"""
from __future__ import annotations

from taichi_gcm.verification.common import ELASTIC, MODES, R, _row, pair_critical_dt, pair_stiffness  # noqa: F401 (re-exported)
from taichi_gcm.verification.dynamics import case_critical_step, case_fragments, case_unbonded, case_zero_damping
from taichi_gcm.verification.loading import case_confinement, case_fast_rate
from taichi_gcm.verification.statics import case_long_edges, case_moduli, case_near_coincident, case_radius_ratio

CASES = {"moduli": case_moduli, "radius_ratio": case_radius_ratio, "near_coincident": case_near_coincident,
         "long_edges": case_long_edges, "confinement": case_confinement, "zero_damping": case_zero_damping,
         "fast_rate": case_fast_rate, "unbonded": case_unbonded, "fragments": case_fragments,
         "critical_step": case_critical_step}
