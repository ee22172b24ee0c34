"""The laws of motion of the integrator and the walls, as pure ``ti.func``s: local
non-viscous damping (eqs. 1-3) and its work, the quasi-static scaled mass (eq. 17-18 with
the (1 + alpha) of docs/engine.md) and the speed of a servo-driven wall.
Tests: tests/test_laws.py, tests/test_mass_scaling.py."""
import taichi as ti

from taichi_gcm.engine.fields import f64, vec3


@ti.func
def damped_increment(force: vec3, velocity: vec3, alpha: f64, mass: f64, dt: f64) -> vec3:
    """The velocity (or spin) after one centred-difference step with local non-viscous
    damping per component (eqs. 1-3, SPEC §1): ``v += (F - alpha |F| sign(v)) / m dt``."""
    v = velocity
    for c in ti.static(range(3)):
        v[c] += (force[c] - alpha * ti.abs(force[c]) * ti.math.sign(v[c])) / mass * dt
    return v


@ti.func
def damping_work(force: vec3, v_old: vec3, v_new: vec3, alpha: f64, dt: f64) -> f64:
    """Work [J] done against local damping in one step of ``damped_increment``: its force
    ``alpha |F| sign(v_old)`` per component times the mid-step velocity ``(v_old + v_new) / 2``
    (so that ``m (v_new^2 - v_old^2) / 2`` equals the work of ``F`` minus this, exactly)."""
    work = 0.0
    for c in ti.static(range(3)):
        work += alpha * ti.abs(force[c]) * ti.math.sign(v_old[c]) * 0.5 * (v_old[c] + v_new[c]) * dt
    return work


@ti.func
def scaled_mass(stiffness: f64, alpha: f64, dt: f64) -> f64:
    """Quasi-static mass (or inertia) from the summed stiffness (eq. 17-18):
    ``m = 0.25 (1 + alpha) k dt^2``. The (1 + alpha) is ours: local damping scales the
    force by up to (1 + alpha) when it opposes the velocity, which makes the paper's 0.25
    unstable for a stiff pair (docs/engine.md, tests/test_mass_scaling.py)."""
    return 0.25 * (1.0 + alpha) * stiffness * dt * dt


@ti.func
def servo_speed(target: f64, force: f64, ksum: f64, gain: f64, vmax: f64, dt: f64) -> f64:
    """Speed of a servo-driven wall along its own normal [m/s]: the step that would close
    the force error through the wall's current contact stiffness, times the gain (< 1),
    ``v = gain (F_target - F) / (k_sum dt)``, clamped to ``vmax`` [m per step] / dt; full
    speed toward the target when nothing touches the wall. Stable for any stiffness."""
    err = target - force
    vcap = vmax / dt
    vn = vcap * ti.math.sign(err)
    if ksum > 0.0:
        vn = ti.math.clamp(gain * err / (ksum * dt), -vcap, vcap)
    return vn
