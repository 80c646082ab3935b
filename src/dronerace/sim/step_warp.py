"""The env step as one Warp kernel (``sim.backend: warp``): one thread per env does all substeps.

Same model, order of operations and constants as :mod:`dronerace.sim.pipeline` (the torch step
stays the reference): sanitize the action, stick curves, then per substep the rate PID, mixer,
rotor lag, thrust/torque + rotor reaction, wrench, semi-implicit Euler or RK4, optional floor.
The constants come from the same objects (:class:`ControllerConsts`, :class:`DynamicsConsts`,
``RotorCfg``) and travel in one ``wp.struct``; they are rounded to float32 exactly as the torch
step rounds its Python-float scalars, so both agree to float32 round-off (fused multiply-adds
and the order of a few sums differ).

Layout (the torch step's component-first storage, in one buffer): the kernel reads the state
from a (30, N) float32 buffer whose rows are the columns of the nine float ``QuadState`` fields,
and the parameters from a (7, N) buffer, and writes one fresh (33 + 17 S, N) buffer per step:
new state rows, ``rate_sp_b`` rows, then per trace field a (C, S, N) block. The returned
tensors are (N, C) / (N, S, C) views of it, so the next step reads the state without a copy.
Per-call overhead is a few Python calls: persistent action and parameter buffers, recorded
launches (``wp.launch(record_cmd=True)``) whose output arguments are swapped in place.
"""

from __future__ import annotations

import itertools
from concurrent.futures import ThreadPoolExecutor

import torch
import warp as wp
from torch import Tensor

from dronerace.errors import DroneraceError
from dronerace.sim.config import Integrator, SimCfg
from dronerace.sim.controller import ControllerConsts
from dronerace.sim.dynamics import DynamicsConsts
from dronerace.sim.rotors import reaction_coef, rotor_positions_frd
from dronerace.sim.state import QuadParams, QuadState

wp.set_module_options({"enable_backward": False, "optimization_level": 3})

STATE_WIDTHS = tuple(t.shape[1] for t in QuadState.create(1, torch.device("cpu")).as_tuple()[:-1])
"""Columns of the float ``QuadState`` fields in declaration order (pos, quat, vel, ang_vel,
rpm, rpm_target, i_term, prev_rate, d_filt; 3, 4, 3, 3, 4, 4, 3, 3, 3): rows of the state buffer."""
PARAM_WIDTHS = (1, 3, 1, 1, 1)
"""Columns of the ``QuadParams`` fields (mass, inertia, thrust_scale, alpha_up, alpha_down)."""
TRACE_WIDTHS = (3, 4, 3, 3, 4)
"""Columns of the per-substep trace fields (pos, quat, vel, ang_vel, motor_cmd)."""
_STATE_ROWS = sum(STATE_WIDTHS)
_S_POS, _S_QUAT, _S_VEL, _S_ANG, _S_RPM, _S_TARGET, _S_I, _S_PREV, _S_D = (
    wp.constant(int(r)) for r in itertools.accumulate((0, *STATE_WIDTHS[:-1])))
_P_MASS, _P_INERTIA, _P_THRUST, _P_UP, _P_DOWN = (
    wp.constant(int(r)) for r in itertools.accumulate((0, *PARAM_WIDTHS[:-1])))
_T_POS, _T_QUAT, _T_VEL, _T_ANG, _T_CMD = (wp.constant(int(r)) for r in itertools.accumulate((0, *TRACE_WIDTHS[:-1])))
"""First row of each field in its buffer (trace: in units of S rows, after _TRACE_ROW)."""
_RATE_SP_ROW = wp.constant(_STATE_ROWS)
_TRACE_ROW = wp.constant(_STATE_ROWS + 3)

MIN_ENVS_PER_THREAD = 256
"""A CPU step is split over ``warp_cpu_threads`` OS threads only in chunks of at least this many
envs: the kernel takes about 1 us per env step, a thread-pool hand-off tens of us."""


@wp.struct
class StepConsts:
    """Every constant of the step, float32 (units as in ControllerConsts / DynamicsConsts / RotorCfg)."""

    safe: wp.vec4  # AETR replacing non-finite action elements
    center: wp.vec3  # rad/s, rate-curve centre sensitivity (roll, pitch, yaw)
    span: wp.vec3  # rad/s, max rate minus centre sensitivity
    expo: wp.vec3  # rate-curve expo g
    expo_rest: wp.vec3  # 1 - g
    c_comp: float  # throttle linearization step 1, G - G^2 / 2
    kp: wp.vec3
    ki: wp.vec3
    kd: wp.vec3
    mix_roll: wp.vec4  # mixer row per rotor
    mix_pitch: wp.vec4
    mix_yaw: wp.vec4
    dt: float  # s
    i_scale: float  # dt / DT_REF
    i_limit: float
    d_alpha: float
    pid_limit: float
    mixer_scale: float
    lin_gain: float  # G
    idle: float
    idle_rest: float  # 1 - idle
    rpm_quad: float  # RPM, steady speed a u^2 + b u
    rpm_lin: float
    thrust_quad: float  # N / RPM^2
    thrust_lin: float  # N / RPM
    torque_quad: float  # N m / RPM^2
    torque_lin: float  # N m / RPM
    reaction: float  # N m / RPM, J_r * 2 pi / 60 / dt
    roll_arm: wp.vec4  # m, FLU torque x arm per rotor (-y_i FRD)
    pitch_arm: wp.vec4  # m, FLU torque y arm per rotor (-x_i FRD)
    spin: wp.vec4  # zeta_i
    gravity: float  # m/s^2, world -z
    drag_quad_t: wp.vec3  # kg/m
    drag_lin_t: wp.vec3  # kg/s
    drag_quad_r: wp.vec3  # kg m^2
    drag_lin_r: wp.vec3  # kg m^2 / s
    half_dt: float  # s, RK4 half step
    sixth_dt: float  # s, RK4 weight dt / 6
    rk4: int  # 1: RK4, 0: semi-implicit Euler
    delayed: int  # 1: the lag tracks the previous substep's steady speed
    has_floor: int
    floor_z: float  # m, world


def make_consts(cfg: SimCfg) -> StepConsts:
    """The constants of ``cfg``, derived as :func:`dronerace.sim.pipeline.make_step_fn` derives them."""
    ck = ControllerConsts.create(cfg)
    dk = DynamicsConsts.create(cfg)
    rc = cfg.rotors
    pos = rotor_positions_frd(cfg.body)
    k = StepConsts()
    k.safe = wp.vec4(*cfg.safe_action)
    k.center, k.span, k.expo = wp.vec3(*ck.center), wp.vec3(*ck.span), wp.vec3(*ck.expo)
    k.expo_rest = wp.vec3(*(1.0 - g for g in ck.expo))
    k.c_comp = ck.c_comp
    k.kp, k.ki, k.kd = wp.vec3(*ck.kp), wp.vec3(*ck.ki), wp.vec3(*ck.kd)
    k.mix_roll, k.mix_pitch, k.mix_yaw = (wp.vec4(*row) for row in ck.mix)
    k.dt, k.i_scale, k.i_limit, k.d_alpha = ck.dt, ck.i_scale, ck.i_limit, ck.d_alpha
    k.pid_limit, k.mixer_scale, k.lin_gain = ck.pid_limit, ck.mixer_scale, ck.lin_gain
    k.idle, k.idle_rest = ck.idle, 1.0 - ck.idle
    k.rpm_quad, k.rpm_lin = rc.rpm_coef_quad, rc.rpm_coef_lin
    k.thrust_quad, k.thrust_lin = rc.thrust_coef_quad, rc.thrust_coef_lin
    k.torque_quad, k.torque_lin = rc.torque_coef_quad, rc.torque_coef_lin
    k.reaction = reaction_coef(rc, cfg.dt)
    k.roll_arm = wp.vec4(*(-y for _, y in pos))
    k.pitch_arm = wp.vec4(*(-x for x, _ in pos))
    k.spin = wp.vec4(*rc.directions)
    k.gravity = dk.gravity
    k.drag_quad_t, k.drag_lin_t = wp.vec3(*dk.drag_quad_t), wp.vec3(*dk.drag_lin_t)
    k.drag_quad_r, k.drag_lin_r = wp.vec3(*dk.drag_quad_r), wp.vec3(*dk.drag_lin_r)
    k.half_dt, k.sixth_dt = 0.5 * dk.dt, dk.dt / 6.0
    k.rk4 = int(cfg.integrator is Integrator.RK4)
    k.delayed = int(rc.extra_step_delay)
    k.has_floor = int(cfg.floor_z is not None)
    k.floor_z = 0.0 if cfg.floor_z is None else cfg.floor_z
    return k


@wp.func
def _rate_axis(x: float, c: float, span: float, g: float, rest: float) -> float:
    """Rate curve of one stick axis: sgn(x) [c|x| + span((1 - g) x^2 + g x^6)] (rad/s)."""
    a = wp.abs(x)
    a2 = a * a
    shape = a2
    if g != 0.0:
        shape = rest * a2 + g * a2 * a2 * a2
    r = c * a + span * shape
    if x < 0.0:
        return -r
    return r


@wp.func
def _cross(a: wp.vec3, b: wp.vec3) -> wp.vec3:
    return wp.vec3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@wp.func
def _rotate(q: wp.vec4, v: wp.vec3, sign: float) -> wp.vec3:
    """R(q) v for sign = 1, R(q)^T v for sign = -1; q = (w, x, y, z) unit, body -> world."""
    u = wp.vec3(sign * q[1], sign * q[2], sign * q[3])
    t = 2.0 * _cross(u, v)
    return v + q[0] * t + _cross(u, t)


@wp.func
def _drag(x: wp.vec3, quad: wp.vec3, lin: wp.vec3) -> wp.vec3:
    """-(quad x |x| + lin x) per axis."""
    return -(wp.cw_mul(wp.cw_mul(quad, x), wp.abs(x)) + wp.cw_mul(lin, x))


@wp.func
def _quat_rate(q: wp.vec4, w: wp.vec3) -> wp.vec4:
    """1/2 q (x) (0, w), 1/s; w rad/s, body FLU."""
    return wp.vec4(0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2]), 0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1]),
                   0.5 * (q[0] * w[1] + q[3] * w[0] - q[1] * w[2]), 0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0]))


@wp.func
def _lin_acc(k: StepConsts, q: wp.vec4, v: wp.vec3, force_b: wp.vec3, mass: float) -> wp.vec3:
    """m/s^2, world: gravity + R(q) (actuator force + drag of the body-frame velocity) / m."""
    f_w = _rotate(q, force_b + _drag(_rotate(q, v, -1.0), k.drag_quad_t, k.drag_lin_t), 1.0)
    return wp.vec3(f_w[0] / mass, f_w[1] / mass, f_w[2] / mass - k.gravity)


@wp.func
def _ang_acc(k: StepConsts, w: wp.vec3, torque_b: wp.vec3, inertia: wp.vec3) -> wp.vec3:
    """rad/s^2, body FLU: J^-1 (actuator torque + drag - w x J w)."""
    gyro = _cross(w, wp.cw_mul(inertia, w))
    return wp.cw_div(torque_b + _drag(w, k.drag_quad_r, k.drag_lin_r) - gyro, inertia)


@wp.func
def _normalize(q: wp.vec4) -> wp.vec4:
    return q * (1.0 / wp.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]))


@wp.func
def _col3(a: wp.array2d(dtype=float), row: int, e: int) -> wp.vec3:
    return wp.vec3(a[row, e], a[row + 1, e], a[row + 2, e])


@wp.func
def _col4(a: wp.array2d(dtype=float), row: int, e: int) -> wp.vec4:
    return wp.vec4(a[row, e], a[row + 1, e], a[row + 2, e], a[row + 3, e])


@wp.func
def _put3(a: wp.array2d(dtype=float), row: int, stride: int, e: int, v: wp.vec3):
    """Write v into rows row, row + stride, row + 2 stride of column e."""
    for c in range(3):
        a[row + c * stride, e] = v[c]


@wp.func
def _put4(a: wp.array2d(dtype=float), row: int, stride: int, e: int, v: wp.vec4):
    for c in range(4):
        a[row + c * stride, e] = v[c]


@wp.kernel
def step_kernel(k: StepConsts, env0: int, substeps: int, actions: wp.array2d(dtype=float),
                state: wp.array2d(dtype=float), params: wp.array2d(dtype=float),
                bad_in: wp.array(dtype=wp.int64), out: wp.array2d(dtype=float), bad_out: wp.array(dtype=wp.int64)):
    """One env step of env ``env0 + tid``.

    actions: (N, 4) AETR; state: (30, N) rows as STATE_WIDTHS; params: (7, N) rows as PARAM_WIDTHS;
    bad_in, bad_out: (N,) bad-action counts; out: (33 + 17 S, N) new state, rate_sp_b (FLU),
    then the (C, S, N) trace blocks of TRACE_WIDTHS.
    """
    e = env0 + wp.tid()
    act = wp.vec4()
    bad = int(0)
    for i in range(4):
        a = actions[e, i]
        if wp.isfinite(a):
            if wp.abs(a) > 1.0:
                bad = 1
            act[i] = wp.clamp(a, -1.0, 1.0)
        else:
            bad = 1
            act[i] = k.safe[i]
    bad_out[e] = bad_in[e] + wp.int64(bad)
    sp = wp.vec3(_rate_axis(act[0], k.center[0], k.span[0], k.expo[0], k.expo_rest[0]),
                 _rate_axis(act[1], k.center[1], k.span[1], k.expo[1], k.expo_rest[1]),
                 _rate_axis(act[3], k.center[2], k.span[2], k.expo[2], k.expo_rest[2]))  # rad/s, FRD
    t = 0.5 * (act[2] + 1.0)
    throttle = t / (1.0 + k.c_comp * (1.0 - t) * (1.0 - t))

    p = _col3(state, _S_POS, e)
    q = _col4(state, _S_QUAT, e)
    v = _col3(state, _S_VEL, e)
    w = _col3(state, _S_ANG, e)
    omega = _col4(state, _S_RPM, e)
    target = _col4(state, _S_TARGET, e)
    i_term = _col3(state, _S_I, e)
    prev = _col3(state, _S_PREV, e)
    d_filt = _col3(state, _S_D, e)
    mass = params[_P_MASS, e]
    inertia = _col3(params, _P_INERTIA, e)
    k_thrust = params[_P_THRUST, e]
    a_up = params[_P_UP, e]
    a_down = params[_P_DOWN, e]

    for s in range(substeps):
        # rate PID (FRD)
        rate = wp.vec3(w[0], -w[1], -w[2])
        pid = wp.vec3()
        for j in range(3):
            err = sp[j] - rate[j]
            i_j = wp.clamp(i_term[j] + k.i_scale * err, -k.i_limit, k.i_limit)
            total = k.kp[j] * err + k.ki[j] * i_j - k.kd[j] * d_filt[j]
            pid[j] = wp.clamp(total, -k.pid_limit, k.pid_limit) / k.mixer_scale
            i_term[j] = i_j
            d_filt[j] = d_filt[j] + k.d_alpha * ((rate[j] - prev[j]) / k.dt - d_filt[j])
        prev = rate
        # mixer, RPY range normalization, airmode, linearization step 2, idle
        u_rpy = k.mix_roll * pid[0] + k.mix_pitch * pid[1] + k.mix_yaw * pid[2]
        hi = wp.max(wp.max(u_rpy[0], u_rpy[1]), wp.max(u_rpy[2], u_rpy[3]))
        lo = wp.min(wp.min(u_rpy[0], u_rpy[1]), wp.min(u_rpy[2], u_rpy[3]))
        scale = 1.0 / wp.max(hi - lo, 1.0)
        thr = wp.min(wp.max(throttle, -lo * scale), 1.0 - hi * scale)
        cmd = wp.vec4()
        steady = wp.vec4()
        d_rpm = wp.vec4()
        f = wp.vec4()
        yaw = wp.vec4()
        for i in range(4):
            u = u_rpy[i] * scale + thr
            u = u * (1.0 + k.lin_gain * (1.0 - u) * (1.0 - u))
            cmd[i] = k.idle + k.idle_rest * u
            steady[i] = (k.rpm_quad * cmd[i] + k.rpm_lin) * cmd[i]
            # rotor lag (exact discrete first-order step), RPM
            goal = steady[i]
            if k.delayed != 0:
                goal = target[i]
            diff = goal - omega[i]
            alpha = a_down
            if diff >= 0.0:
                alpha = a_up
            d_rpm[i] = (1.0 - alpha) * diff
            omega[i] = omega[i] + d_rpm[i]
            f[i] = (k.thrust_quad * omega[i] + k.thrust_lin) * omega[i] * k_thrust
            yaw[i] = (k.torque_quad * omega[i] + k.torque_lin) * omega[i] + k.reaction * d_rpm[i]
        target = steady
        # wrench, body FLU
        force_b = wp.vec3(0.0, 0.0, f[0] + f[1] + f[2] + f[3])
        torque_b = wp.vec3(wp.dot(k.roll_arm, f), wp.dot(k.pitch_arm, f), wp.dot(k.spin, yaw))
        if k.rk4 != 0:
            k1p = v
            k1q = _quat_rate(q, w)
            k1v = _lin_acc(k, q, v, force_b, mass)
            k1w = _ang_acc(k, w, torque_b, inertia)
            q2 = q + k.half_dt * k1q
            v2 = v + k.half_dt * k1v
            w2 = w + k.half_dt * k1w
            k2q = _quat_rate(q2, w2)
            k2v = _lin_acc(k, q2, v2, force_b, mass)
            k2w = _ang_acc(k, w2, torque_b, inertia)
            q3 = q + k.half_dt * k2q
            v3 = v + k.half_dt * k2v
            w3 = w + k.half_dt * k2w
            k3q = _quat_rate(q3, w3)
            k3v = _lin_acc(k, q3, v3, force_b, mass)
            k3w = _ang_acc(k, w3, torque_b, inertia)
            q4 = q + k.dt * k3q
            v4 = v + k.dt * k3v
            w4 = w + k.dt * k3w
            k4q = _quat_rate(q4, w4)
            k4v = _lin_acc(k, q4, v4, force_b, mass)
            k4w = _ang_acc(k, w4, torque_b, inertia)
            p = p + k.sixth_dt * (k1p + 2.0 * v2 + 2.0 * v3 + v4)
            q = _normalize(q + k.sixth_dt * (k1q + 2.0 * k2q + 2.0 * k3q + k4q))
            v = v + k.sixth_dt * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
            w = w + k.sixth_dt * (k1w + 2.0 * k2w + 2.0 * k3w + k4w)
        else:
            acc = _lin_acc(k, q, v, force_b, mass)
            ang_acc = _ang_acc(k, w, torque_b, inertia)
            v = v + k.dt * acc
            w = w + k.dt * ang_acc
            p = p + k.dt * v
            q = _normalize(q + k.dt * _quat_rate(q, w))
        if k.has_floor != 0:
            if p[2] < k.floor_z:
                p[2] = k.floor_z
                v[2] = wp.max(v[2], 0.0)
        row = _TRACE_ROW + s
        _put3(out, row + _T_POS * substeps, substeps, e, p)
        _put4(out, row + _T_QUAT * substeps, substeps, e, q)
        _put3(out, row + _T_VEL * substeps, substeps, e, v)
        _put3(out, row + _T_ANG * substeps, substeps, e, w)
        _put4(out, row + _T_CMD * substeps, substeps, e, cmd)

    _put3(out, _S_POS, 1, e, p)
    _put4(out, _S_QUAT, 1, e, q)
    _put3(out, _S_VEL, 1, e, v)
    _put3(out, _S_ANG, 1, e, w)
    _put4(out, _S_RPM, 1, e, omega)
    _put4(out, _S_TARGET, 1, e, target)
    _put3(out, _S_I, 1, e, i_term)
    _put3(out, _S_PREV, 1, e, prev)
    _put3(out, _S_D, 1, e, d_filt)
    _put3(out, _RATE_SP_ROW, 1, e, wp.vec3(sp[0], -sp[1], -sp[2]))


class _Columns:
    """A (rows, N) float32 buffer and the (N, C) views of it that stand for one dataclass's fields."""

    def __init__(self, buf: Tensor, widths: tuple[int, ...], array: wp.array):
        """``array``: a Warp view whose first rows are ``buf`` (it may hold more rows below)."""
        self.buf = buf
        self.views = buf.T.split(widths, dim=1)
        self.array = array

    @classmethod
    def pack(cls, tensors: tuple[Tensor, ...], widths: tuple[int, ...], wp_device: wp.Device) -> _Columns:
        """Copy (N, C) tensors into a new buffer."""
        got = tuple(t.shape[-1] if t.dim() == 2 else None for t in tensors)
        if got != widths:
            raise DroneraceError(f"warp step: expected (N, C) fields with C = {widths}, got {got}")
        buf = torch.cat([t.T.to(torch.float32) for t in tensors])
        return cls(buf, widths, _wp_view(buf, wp_device))

    def holds(self, tensors: tuple[Tensor, ...]) -> bool:
        """True if ``tensors`` are exactly this buffer's views (then the buffer is current)."""
        return all(a is b for a, b in zip(tensors, self.views))


def _wp_view(t: Tensor, wp_device: wp.Device) -> wp.array:
    """Warp view of a contiguous float32 or int64 tensor (no copy; ``t`` must outlive it)."""
    dtype = wp.int64 if t.dtype == torch.int64 else wp.float32
    return wp.array(ptr=t.data_ptr(), shape=tuple(t.shape), dtype=dtype, device=wp_device)


class WarpStep:
    """The warp env step of one ``Quadrotor``: call it like the torch step function of the pipeline.

    ``step(actions, *QuadState.as_tuple(), *QuadParams.as_tuple())`` returns the same tuple as
    :func:`dronerace.sim.pipeline.make_step_fn`'s function. The state and parameters are read
    in place when they are the views this object handed out (the state of its last step, the
    parameters of :meth:`adopt_params`); any other tensors are packed first (correct, slower).
    """

    def __init__(self, cfg: SimCfg, num_envs: int, device: torch.device):
        self._pool: ThreadPoolExecutor | None = None
        wp.init()
        self.num_envs, self.substeps, self.device = num_envs, cfg.substeps, device
        self.wp_device = wp.device_from_torch(device)
        self._out_rows = _TRACE_ROW + sum(TRACE_WIDTHS) * cfg.substeps
        self._actions = torch.zeros(num_envs, 4, device=device)
        self._state: _Columns | None = None
        self._params: _Columns | None = None
        self._bad: tuple[Tensor, Tensor, wp.array] | None = None  # (given, contiguous, Warp view) counts
        consts = make_consts(cfg)
        per_thread = max(MIN_ENVS_PER_THREAD, -(-num_envs // cfg.warp_cpu_threads))
        threads = -(-num_envs // per_thread) if self.wp_device.is_cpu else 1
        bounds = torch.linspace(0, num_envs, threads + 1).round().long().tolist()
        placeholder = wp.empty(0, dtype=wp.int64, device=self.wp_device)
        placeholder2d = wp.empty((0, 0), dtype=wp.float32, device=self.wp_device)
        self._launches = [
            wp.launch(step_kernel, dim=b - a, device=self.wp_device, record_cmd=True,
                      inputs=[consts, a, cfg.substeps, _wp_view(self._actions, self.wp_device), placeholder2d,
                              placeholder2d, placeholder, placeholder2d, placeholder])
            for a, b in itertools.pairwise(bounds)]
        self._pool = ThreadPoolExecutor(len(self._launches)) if len(self._launches) > 1 else None

    def adopt_params(self, params: QuadParams) -> QuadParams:
        """Copy ``params`` into the persistent parameter buffer; returns its views (write into those)."""
        self._use_params(params.as_tuple())
        return QuadParams(*self._params.views)

    def __call__(self, actions: Tensor, *args: Tensor) -> tuple[Tensor, ...]:
        """One env step; arguments and results as the pipeline's step function (see class doc)."""
        n = len(STATE_WIDTHS)
        state, bad_in, params = args[:n], args[n], args[n + 1:]
        if self._state is None or not self._state.holds(state):
            self._state = _Columns.pack(state, STATE_WIDTHS, self.wp_device)
        if self._params is None or not self._params.holds(params):
            self._use_params(params)
        if self._bad is None or self._bad[0] is not bad_in:
            contiguous = bad_in.contiguous()
            self._bad = (bad_in, contiguous, _wp_view(contiguous, self.wp_device))
        self._actions.copy_(actions)
        out = torch.empty(self._out_rows, self.num_envs, device=self.device)
        bad_out = torch.empty(self.num_envs, dtype=torch.int64, device=self.device)
        out_wp, bad_out_wp = _wp_view(out, self.wp_device), _wp_view(bad_out, self.wp_device)
        for index, array in ((4, self._state.array), (6, self._bad[2]), (7, out_wp), (8, bad_out_wp)):
            self._set_arg(index, array)
        if self._pool is not None:
            list(self._pool.map(wp.Launch.launch, self._launches))
        else:  # on CUDA: torch's current stream, ordered with the torch ops around the step
            self._launches[0].launch(None if self.wp_device.is_cpu else wp.stream_from_torch(self.device))
        prev_pos, prev_quat = state[0], state[1]
        # the next step reads its state rows from this output (rows 0 .. 29 of the same array)
        self._state = _Columns(out[:_STATE_ROWS], STATE_WIDTHS, out_wp)
        self._bad = (bad_out, bad_out, bad_out_wp)
        # the trace blocks are consecutive (C, S, N) blocks, i.e. one (17, S, N) block
        trace = out[_TRACE_ROW:].view(-1, self.substeps, self.num_envs).permute(2, 1, 0).split(TRACE_WIDTHS, dim=2)
        return (*self._state.views, bad_out, *trace, prev_pos, prev_quat, out[_RATE_SP_ROW:_TRACE_ROW].T)

    def _use_params(self, params: tuple[Tensor, ...]) -> None:
        """Pack the (N, C) parameter fields into a new persistent buffer and point the kernel at it."""
        self._params = _Columns.pack(params, PARAM_WIDTHS, self.wp_device)
        self._set_arg(5, self._params.array)

    def _set_arg(self, index: int, array: wp.array) -> None:
        """Point kernel argument ``index`` (4 state, 5 params, 6 bad_in, 7 out, 8 bad_out) at ``array``."""
        for launch in self._launches:
            launch.set_param_at_index(index, array)

    def close(self) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def __del__(self) -> None:
        self.close()
