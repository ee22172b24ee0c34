"""Frame kinematics shared by bonds and unbonded contacts, as pure ``ti.func``s: carrying a
bond's in-plane axis with its normal (``rotate_frame``) and rotating a stored vector by a
step's incremental rotation (``rotate_vector``, an unbonded contact's shear force)."""
import taichi as ti

from taichi_gcm.engine.fields import f64, vec3


@ti.func
def rotate_frame(n_old: vec3, n_new: vec3, s_old: vec3, twist: f64) -> vec3:
    """Carry the in-plane axis ``s`` with the bond: the exact rotation taking ``n_old`` to
    ``n_new`` (for ``s`` normal to ``n_old``, Rodrigues reduces to
    ``s - (s . n_new) / (1 + c) (n_old + n_new)``, whose result is normal to ``n_new`` for
    any ``s``, so round-off never accumulates off the plane), then the twist about
    ``n_new``, then one Newton step of the length (``s (3 - |s|^2) / 2``: the rotation keeps
    the length, so its error is round-off and the step squares it). Same result as
    ``rotate_vector`` + re-projection + ``normalized()`` to 1e-15, without the square root and
    divisions on the bond's dependent chain (x1.15 on the bond phase, docs/performance.md)."""
    c = n_old.dot(n_new)                       # >= bonds.BOND_TURN_COS, checked by the caller
    s1 = s_old - (s_old.dot(n_new) / (1.0 + c)) * (n_old + n_new)
    sn, omc = twist - twist ** 3 / 6.0, 0.5 * twist ** 2 - twist ** 4 / 24.0
    if ti.abs(twist) > 1e-3:
        sn, omc = ti.sin(twist), 1.0 - ti.cos(twist)
    s2 = (1.0 - omc) * s1 + sn * n_new.cross(s1)
    len2 = s2.dot(s2)
    if ti.abs(len2 - 1.0) > 1e-6:              # not a unit vector to begin with
        s2 = s2 / ti.sqrt(len2)
        len2 = 1.0
    return s2 * (1.5 - 0.5 * len2)


@ti.func
def rotate_vector(n_old: vec3, n_new: vec3, v: vec3, twist: f64) -> vec3:
    """Rotate ``v`` by the exact rotation taking unit ``n_old`` to unit ``n_new``
    (Rodrigues, written without trigonometry), then by ``twist`` radians about ``n_new``."""
    c = n_old.dot(n_new)
    k = n_old.cross(n_new)
    v1 = c * v + k.cross(v) + (k.dot(v) / (1.0 + c)) * k
    # sin and 1 - cos of the twist: Taylor series for the tiny angles of a step (exact to
    # round-off below 1e-3 rad; a trigonometric call costs more than a whole point law)
    sn, omc = twist - twist ** 3 / 6.0, 0.5 * twist ** 2 - twist ** 4 / 24.0
    if ti.abs(twist) > 1e-3:
        sn, omc = ti.sin(twist), 1.0 - ti.cos(twist)
    return v1 + sn * n_new.cross(v1) - omc * (v1 - n_new.dot(v1) * n_new)
