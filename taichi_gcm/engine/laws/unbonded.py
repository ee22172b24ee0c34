"""The unbonded (frictional, non-cohesive) contact law, as pure ``ti.func``s: the stiffness of
a contact between two particles that are not bonded (eq. 19 with ``d0 = R_A + R_B``) and its
force (no tension, Coulomb friction). Genesis' NumPy twin of the stiffness is
packing.contact_stiffness. Tests: tests/test_laws.py."""
import taichi as ti

from taichi_gcm.engine.fields import f64, vec3

PI = 3.141592653589793


@ti.func
def unbonded_stiffness(E: f64, eta: f64, ri: f64, rj: f64):
    """(Kn, Ks) of an unbonded contact: eq. 19 with ``d0 = R_A + R_B``,
    ``Kn = E_c pi Rmin^2 / (R_A + R_B)``, ``Ks = eta Kn`` [N/m]."""
    rmin = ti.min(ri, rj)
    kn = E * PI * rmin * rmin / (ri + rj)
    return kn, eta * kn


@ti.func
def unbonded_force(kn: f64, ks: f64, mu: f64, overlap: f64, n: vec3, fs: vec3, vrel: vec3, dt: f64):
    """(Fn, Fs, slipped) of an unbonded contact: ``Fn = Kn overlap`` (no tension), the
    carried shear force ``fs`` [N] plus ``-Ks v_shear dt``, scaled back to Coulomb's
    ``|Fs| <= mu Fn``; ``slipped`` [J] is the friction work of the step (the carried force
    times the slip the trial spring could not hold)."""
    carried = fs
    fs -= ks * (vrel - vrel.dot(n) * n) * dt
    fn = kn * overlap
    mag = fs.norm()
    slipped = 0.0
    if mag > mu * fn:
        trial = fs
        fs *= mu * fn / mag
        if ks > 0.0:
            slipped = carried.dot(trial - fs) / ks       # as the bond points' (``_gcm_point``)
    return fn, fs, slipped
