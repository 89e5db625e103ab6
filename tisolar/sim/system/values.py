"""Named values that travel between the engine's parts inside a kernel (Taichi structs), so a
call reads ``assemble(i, t, StepFactors(cm=…, cc=…, ck=…, s=…, load=…), mode)`` and a contact is
``c.normal``, ``c.depth`` rather than the fourth of eight unpacked scalars."""
import taichi as ti

__all__ = ["StepFactors", "ContactForce"]


@ti.dataclass
class StepFactors:
    """What the Newton system of one equilibrium is assembled with.

    cm, cc, ck: the factors on M, C = −∂Q/∂v and K = ∂(f_int − Q + Φ_qᵀλ)/∂q;
    s: the scale of the dynamic residual rows (h²β; 1 for statics and the initial accelerations);
    load: the factor on the tip load and the thermal loads (static load stepping; 1 otherwise).
    """
    cm: ti.f64
    cc: ti.f64
    ck: ti.f64
    s: ti.f64
    load: ti.f64


@ti.dataclass
class ContactForce:
    """The pin–sleeve contact at one state of the joint coordinates.

    q: its generalized force on the 7 joint coordinates; normal, friction: F_N, F_T [N];
    depth: the penetration δ [m] (≤ 0 apart); slip_rate: the tangential slip speed v_t [m/s];
    depth_rate: δ̇ [m/s]; direction: φ*, the contact direction in the body frame [rad];
    arm: h = R_s + w(φ*), the sleeve's local radius there [m].
    """
    q: ti.types.vector(7, ti.f64)
    normal: ti.f64
    friction: ti.f64
    depth: ti.f64
    slip_rate: ti.f64
    depth_rate: ti.f64
    direction: ti.f64
    arm: ti.f64
