"""Joint torque bounds from the robot's dynamic model for its tool: per move, and as a box.

The planner's bounds (RAPID.md rule 6) are per move and along the move's own path: a joint
move's path speed and acceleration on its joint line (:func:`joint_line_limits`), a linear
path's second-order torque constraint (:class:`PathTorque`), both within TORQUE_MARGIN of
N·τ_m,max (what the margin covers: :data:`TORQUE_MARGIN`, robots/motion/MOTION.md). The
worst-sign box below is the documented fallback: the working-range limits ``robot.limits``
and the limits of a zone hand-over, whose torque the planner then checks densely.

The box:

An ABB controller sets the acceleration from its dynamic model for the payload in tooldata
(shared/reference/RAPID.md, "How the controller behaves", rules 1 and 6): the slowest of
joint speed and motor torque wins. This module finds acceleration limits per axis that are
safe for every combination of axes on a set of configurations: over the whole working range
(``robot.limits``, the worst case) or on one move's own configurations
(:func:`path_acceleration_limits`, which the motion planner, robots/motion/__init__.py, uses
per move).

The constraint (equation of motion (2.1) of the thesis, τ = A(q)q̈ + J(q, q̇) + Q(q), with the
drives' rotor inertia, friction and the gravity balancer): for every configuration q of a
grid over the working range, with every axis accelerating at its limit a_k at the same time
in the worst sign combination,

    Σ_k |M_jk(q) + δ_jk·N_k²·J_m,k|·a_k + |g_j(q) − τ_bal,j(q)| + τ_c,j + b_v,j·v_max,j
        ≤ margin·τ_max,j                                                            (★)

for every joint j. The viscous friction b_v·v_max is taken at the axis' top speed, and the
margin (default :data:`TORQUE_MARGIN`) keeps the rest of the torque for what (★) leaves out:
the friction's rise when the joints are cold (drive.toml: −0.6 %/K, about +12 % of the friction
at 0 °C) and the Coriolis and centrifugal torques J(q, q̇) of the moving arm. The margin covers
J only at moderate speeds: with every axis at top speed at once, :func:`velocity_torque_bound_nm`
finds up to 0.97·τ_max on axis 1 of the IRB 6640 with its gun
(scripts/estimate_joint_acceleration.py prints it), which no constant acceleration box can
cover. Such states need full speed on all axes together; if a plan reaches one, the MuJoCo
plant clips the torque at ±τ_max and robots/energy/run.py warns of the saturation.

(★) is linear in a: the limits must lie in a polytope. Of all boxes 0 < a ≤ a_cap (the
mechanical cap of limits.toml) inside it, :func:`torque_limited_accelerations` returns the
one of largest volume, i.e. it maximises Σ_j log a_j. Why that box:

- the other candidates need a reference direction a_ref (largest a = λ·a_ref, or a linear
  programme maximising Σ a_j/a_ref,j) and their answer depends on it; the linear programme
  also ends in a vertex that drops whole axes to zero (for the IRB 6640 with its gun it gives
  axis 3 nothing);
- the largest box is independent of units and scaling, unique (strictly concave objective)
  and gives every axis a positive share; a move limited by its acceleration lasts ∝ a^(-1/2),
  so the box also minimises the product of the axes' acceleration-limited move times.

The grid (:func:`working_range_grid`) holds q1 = 0: axis 1 of every registered robot turns
about the vertical, so M and g do not depend on q1 (tests/robots/test_dynamic_limits.py checks
it). Axes 2..n are sampled, 4 and 6 included: the IRB 6640's spot gun has its COM 0.30 m off
axis 6, so q4 and q6 change the gravity and inertia of the wrist axes by up to ≈ 20 % of their
torque limit.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize
from scipy.stats import qmc

from robots.chain.drive import DriveParameters
from robots.errors import ParameterFileError
from robots.memo import Memo
from robots.model.balancer import Balancer
from robots.model.limits import JointLimits

#: share of N·τ_m,max the planned nominal torque may use [1]; choice, 10 % kept for what the
#: nominal model leaves out: cold-joint friction (drive.toml: −0.6 %/K, +12 % of the friction at
#: 0 °C, ≤ 1 % of τ_max), the true robot's model error (the MuJoCo plant of
#: robots/energy/plant.py: ±4 % mass, ±3 % inertia, ±5 % payload, a few % of τ_max on gravity
#: and inertia torques) and the torque between check samples; in the box (★) also the
#: Coriolis and centrifugal torques, which the per-move bounds include
TORQUE_MARGIN = 0.9
#: configurations of the design grid: 2⁹ points of a scrambled Sobol sequence over the five
#: axes 2..6 (a power of 2 keeps the sequence balanced); a few hundred suffice because the
#: gravity and inertia vary smoothly, and the dense check in the tests uses another seed [1]
DESIGN_GRID_SIZE = 512
#: seed of the design grid's scrambling [1]
DESIGN_GRID_SEED = 0


def working_range_grid(limits: JointLimits, n_configurations: int, seed: int) -> np.ndarray:
    """Quasi-random configurations over the working range, axis 1 held at 0.

    Axes 2..n are sampled by a scrambled Sobol sequence over their range; an axis whose range
    spans a full turn or more is sampled over one turn [−π, π) (M and g are 2π-periodic in it).

    Args:
        limits: the joint ranges.
        n_configurations: number of configurations (a power of 2 keeps the Sobol sequence
            balanced).
        seed: seed of the scrambling.

    Returns:
        Joint positions [rad]. Shape (n_configurations, n_joints).
    """
    lo = np.asarray(limits.position_min_rad, dtype=float)
    hi = np.asarray(limits.position_max_rad, dtype=float)
    full_turn = hi - lo >= 2.0 * np.pi
    lo = np.where(full_turn, -np.pi, lo)
    hi = np.where(full_turn, np.pi, hi)
    n = limits.n_joints
    unit = qmc.Sobol(n - 1, scramble=True, seed=seed).random(n_configurations)
    q = np.zeros((n_configurations, n))
    q[:, 1:] = lo[1:] + unit * (hi[1:] - lo[1:])
    return q


def torque_constraint_rows(
    pin_model: pin.Model,
    drive: DriveParameters,
    limits: JointLimits,
    balancer: Balancer | None,
    q_grid: np.ndarray,
    torque_margin: float = TORQUE_MARGIN,
) -> tuple[np.ndarray, np.ndarray]:
    """The linear constraints (★) of the module docstring, one row per joint and configuration.

    Args:
        pin_model: rigid bodies with the tool (Robot.pin_model).
        drive: rotor inertia, friction.
        limits: torque limit and joint speeds.
        balancer: gravity balancer, or None.
        q_grid: configurations [rad]. Shape (n_configurations, n_joints).
        torque_margin: share of the torque limit that may be used, in (0, 1].

    Returns:
        (|M + N²J_m| rows [kg·m²], right-hand sides [N·m]): a satisfies (★) iff
        rows @ a <= rhs. Shapes (n_configurations·n_joints, n_joints) and
        (n_configurations·n_joints,).
    """
    if not 0.0 < torque_margin <= 1.0:
        raise ValueError(f"torque_margin must be in (0, 1], got {torque_margin!r}")
    q_grid = np.atleast_2d(np.asarray(q_grid, dtype=float))
    n = pin_model.nv
    data = pin_model.createData()
    rotor = np.diag(drive.reflected_rotor_inertia_kgm2)
    # The working-range box is the fallback and the worst case over the whole range (every
    # axis at top speed and at its limit at once); it leaves the gear loss to the margin, unlike
    # the per-move bounds (free_torque_nm): with it, a UR5 with its rated payload could not be
    # built (joint 2 at the stretched pose would need 135 N*m of its 0.9 x 150 N*m).
    free_torque = (
        torque_margin * np.asarray(limits.max_torque_nm)
        - drive.coulomb_friction_nm
        - drive.viscous_friction_nms_per_rad * limits.max_velocity_rad_s
    )
    rows = np.empty((len(q_grid), n, n))
    rhs = np.empty((len(q_grid), n))
    for i, q in enumerate(q_grid):
        mass = pin.crba(pin_model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T  # crba fills the upper triangle
        rows[i] = np.abs(mass + rotor)
        gravity = pin.computeGeneralizedGravity(pin_model, data, q)
        if balancer is not None:
            gravity = gravity - balancer.torque_nm(q)
        rhs[i] = free_torque - np.abs(gravity)
    return rows.reshape(-1, n), rhs.reshape(-1)


def torque_limited_accelerations(
    pin_model: pin.Model,
    drive: DriveParameters,
    limits: JointLimits,
    balancer: Balancer | None,
    q_grid: np.ndarray,
    torque_margin: float = TORQUE_MARGIN,
) -> np.ndarray:
    """The largest box of joint accelerations that every configuration's torques allow.

    Maximises Σ_j log a_j subject to (★) at every configuration of ``q_grid`` and
    0 < a ≤ ``limits.max_acceleration_rad_s2`` (the mechanical cap); see the module docstring.

    Args:
        pin_model: rigid bodies with the tool (Robot.pin_model).
        drive: rotor inertia, friction.
        limits: torque limit, joint speeds and the mechanical acceleration cap.
        balancer: gravity balancer, or None.
        q_grid: configurations [rad], e.g. :func:`working_range_grid`. Shape
            (n_configurations, n_joints).
        torque_margin: share of the torque limit that may be used, in (0, 1].

    Returns:
        Acceleration limit per joint [rad/s²]. Shape (n_joints,).

    Raises:
        ParameterFileError: some configuration needs more than ``torque_margin``·τ_max just
            to hold the arm and tool and overcome friction at top speed (a tool too heavy).
    """
    rows, rhs = torque_constraint_rows(pin_model, drive, limits, balancer, q_grid, torque_margin)
    n = pin_model.nv
    cap = np.asarray(limits.max_acceleration_rad_s2, dtype=float)
    worst = int(np.argmin(rhs))
    if rhs[worst] <= 0.0:
        q = np.atleast_2d(q_grid)[worst // n]
        tau_max = float(limits.max_torque_nm[worst % n])
        raise ParameterFileError(
            f"joint {worst % n + 1}: holding the arm and tool at q = {np.round(q, 3).tolist()} "
            f"rad with friction at top speed needs {torque_margin * tau_max - rhs[worst]:.0f} N*m, "
            f"more than {torque_margin:g} x the torque limit {tau_max:.0f} N*m"
        )
    # a feasible start: every axis at its single-axis worst case, scaled into the polytope
    start = np.minimum(_single_axis(rows, rhs, n), cap)
    start *= 0.99 * min(1.0, float(np.min(rhs / (rows @ start))))
    # scaled variables x = a/start keep the problem of order 1
    scaled_rows = rows * start[None, :]
    result = minimize(
        lambda x: -float(np.sum(np.log(x))),
        np.ones(n),
        jac=lambda x: -1.0 / x,
        method="SLSQP",
        bounds=[(1e-6, c / s) for c, s in zip(cap, start, strict=True)],
        constraints=[
            {"type": "ineq", "fun": lambda x: rhs - scaled_rows @ x, "jac": lambda x: -scaled_rows}
        ],
        options={"maxiter": 200, "ftol": 1e-10},
    )
    x = np.clip(result.x, 1e-6, cap / start)
    # SLSQP may end a hair outside the polytope: scale back in (and 1e-12 further, for the
    # round-off of the product), so (★) holds exactly
    x *= min(1.0, float(np.min(rhs / (scaled_rows @ x)))) * (1.0 - 1e-12)  # 1e-12: round-off
    if not np.sum(np.log(x)) > 0.0:  # no better than the start (a failed solve): keep the start
        x = np.ones(n)
    return np.minimum(x * start, cap)


def _single_axis(rows: np.ndarray, rhs: np.ndarray, n: int) -> np.ndarray:
    """Each axis alone (the others at rest): min over the grid of rhs_j / |A_jj| [rad/s²]."""
    diag = rows.reshape(-1, n, n)[:, np.arange(n), np.arange(n)].reshape(-1)
    return np.min((rhs / diag).reshape(-1, n), axis=0)


def torque_bound_at_rest_nm(
    pin_model: pin.Model,
    drive: DriveParameters,
    balancer: Balancer | None,
    q_grid: np.ndarray,
    accelerations_rad_s2: np.ndarray,
) -> np.ndarray:
    """Largest joint torque at rest with every axis at ±its acceleration, worst signs [N·m].

    Σ_k |M_jk + δ_jk·N_k²J_m,k|·a_k + |g_j − τ_bal,j| + τ_c,j per configuration: the motor
    torque needed to start from standstill with the acceleration limits in the worst sign
    combination (Coulomb friction opposing).

    Returns:
        Shape (n_configurations, n_joints).
    """
    q_grid = np.atleast_2d(np.asarray(q_grid, dtype=float))
    a = np.asarray(accelerations_rad_s2, dtype=float)
    data = pin_model.createData()
    rotor = np.diag(drive.reflected_rotor_inertia_kgm2)
    out = np.empty_like(q_grid)
    for i, q in enumerate(q_grid):
        mass = pin.crba(pin_model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        gravity = pin.computeGeneralizedGravity(pin_model, data, q)
        if balancer is not None:
            gravity = gravity - balancer.torque_nm(q)
        out[i] = np.abs(mass + rotor) @ a + np.abs(gravity) + drive.coulomb_friction_nm
    return out


def velocity_torque_bound_nm(
    pin_model: pin.Model, limits: JointLimits, q_grid: np.ndarray
) -> np.ndarray:
    """Largest Coriolis and centrifugal torque |J(q, q̇)| at the speed box's corners [N·m].

    J(q, q̇) = C(q, q̇)q̇ is quadratic in q̇ (q̇ and −q̇ give the same torque, so half the 2ⁿ
    corners |q̇_k| = v_max,k are tried). A diagnostic of what the torque margin must cover,
    not a proof: an indefinite quadratic can have its extreme inside the box.

    Returns:
        Max over the grid and the corners, per joint. Shape (n_joints,).
    """
    q_grid = np.atleast_2d(np.asarray(q_grid, dtype=float))
    n = pin_model.nv
    data = pin_model.createData()
    signs = np.array(np.meshgrid(*[[1.0, -1.0]] * (n - 1), indexing="ij")).reshape(n - 1, -1).T
    corners = np.hstack([np.ones((len(signs), 1)), signs]) * np.asarray(limits.max_velocity_rad_s)
    zero = np.zeros(n)
    worst = np.zeros(n)
    for q in q_grid:
        gravity = pin.computeGeneralizedGravity(pin_model, data, q)
        for v in corners:
            worst = np.maximum(worst, np.abs(pin.rnea(pin_model, data, q, v, zero) - gravity))
    return worst


def path_acceleration_limits(robot, q_path: np.ndarray) -> np.ndarray:
    """The controller's acceleration limits for one move: (★) on the move's own configurations.

    RAPID.md rule 6: the controller sets the acceleration from its dynamic model for the payload
    and the path at hand, not from one worst case over the working range. A move whose
    configurations are in ``q_path`` gets the largest box of accelerations that (★) allows at
    every one of them, with the robot's tool, capped by the mechanical cap. The box is at least
    as safe as ``robot.limits`` (the working-range box) on that path, and usually larger.

    Args:
        robot: the robot (Robot from robots.model.robot), with its tool.
        q_path: configurations the move passes through, e.g. samples of its joint path [rad].
            Shape (n_configurations, n_joints).

    Returns:
        Acceleration limit per joint [rad/s²]. Shape (n_joints,).
    """
    return torque_limited_accelerations(
        robot.pin_model,
        robot.drive,
        robot.mechanical_limits,
        robot.balancer,
        np.atleast_2d(np.asarray(q_path, dtype=float)),
    )


# --- Per-move torque bounds: the planner's limits (RAPID.md rule 6) -------------------------
#
# τ(s) = a(s)·s̈ + b(s)·ṡ² + c(s) + τ_f along a geometric path q(s), with
#   a = (M(q) + N²J_m)·q′,  b = (M(q) + N²J_m)·q″ + C(q, q′)·q′,  c = g(q) − τ_bal(q),
# and the friction τ_f bounded by τ_c + b_v·|q̇|. The bound of each joint is
# TORQUE_MARGIN·N·τ_m,max; what the margin covers is said at TORQUE_MARGIN above and in
# robots/motion/MOTION.md ("Torque-limited time laws").

#: configurations of a joint move's straight joint line at which its torque bound is taken:
#: M, C and g change smoothly along a move, and 25 points leave < 1/24 of the line between two
#: of them; the planner's dense torque check (robots/motion/torque_check.py) is the safety net [1]
JOINT_LINE_SAMPLES = 25
#: path speeds tried for a joint move, as fractions of its top speed: the fastest
#: acceleration-limited rest-to-rest time wins (a lower speed leaves more torque for the
#: acceleration where the Coriolis and centrifugal terms are large) [1]
_LINE_SPEED_FRACTIONS = 1.0 - np.arange(32) / 32.0


#: :func:`path_torque_coefficients` results kept in this process [1] (choice: a sweep plans an
#: operation's linear groups at ~12 settings on the same joint path, and the coefficients
#: (three RNEA per sample) do not depend on the setting; a Station A batch has ~50 groups,
#: each with its path and the single-axis calls of :func:`single_axis_accelerations`).
COEFFICIENT_MEMO_SIZE = 512
#: by (the model objects' ids, a digest of q, q′, q″); an entry holds the model objects
#: themselves, so a hit is the same model (an id is only reused after its object is gone)
_COEFFICIENTS = Memo(COEFFICIENT_MEMO_SIZE)


def path_torque_coefficients(
    pin_model: pin.Model,
    drive: DriveParameters,
    balancer: Balancer | None,
    q: np.ndarray,
    dq_ds: np.ndarray,
    d2q_ds2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coefficients of τ = a·s̈ + b·ṡ² + c on a path q(s) (friction apart).

    From RNEA (2.1): RNEA(q, 0, q′) − g = M·q′ and RNEA(q, q′, q″) − g = M·q″ + C(q, q′)·q′;
    the rotor inertia adds N²J_m·q′ to a and N²J_m·q″ to b; c = g − τ_bal.

    Args:
        pin_model: rigid bodies with the tool (Robot.pin_model).
        drive: rotor inertia.
        balancer: gravity balancer, or None.
        q, dq_ds, d2q_ds2: the path and its derivatives at the samples [rad, rad/unit,
            rad/unit²]. Shape (n_samples, n_joints).

    Returns:
        (a [N·m per unit path acceleration], b [N·m per unit path speed²], c [N·m]). Each
        shape (n_samples, n_joints), read-only: memoised (:data:`COEFFICIENT_MEMO_SIZE`),
        the same arrays for every call with the same model objects and doubles.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    d1 = np.atleast_2d(np.asarray(dq_ds, dtype=float))
    d2 = np.atleast_2d(np.asarray(d2q_ds2, dtype=float))
    h = hashlib.blake2b(digest_size=16)
    for x in (q, d1, d2):
        h.update(repr(x.shape).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    key = (id(pin_model), id(drive), id(balancer), h.digest())
    hit = _COEFFICIENTS.entries.get(key)
    if hit is None or hit[0] is not pin_model or hit[1] is not drive or hit[2] is not balancer:
        _COEFFICIENTS.entries.pop(key, None)  # (an id reused by another model)
        hit = _COEFFICIENTS.get(
            key,
            lambda: (
                pin_model,
                drive,
                balancer,
                _coefficients(pin_model, drive, balancer, q, d1, d2),
            ),
        )
    return hit[3]


def _coefficients(pin_model, drive, balancer, q, d1, d2):
    """:func:`path_torque_coefficients` computed (read-only arrays)."""
    data = pin_model.createData()
    zero = np.zeros(pin_model.nv)
    rnea = pin.rnea
    gravity = np.array([pin.computeGeneralizedGravity(pin_model, data, qk).copy() for qk in q])
    a = np.array([rnea(pin_model, data, qk, zero, vk) for qk, vk in zip(q, d1, strict=True)])
    b = np.array([rnea(pin_model, data, qk, vk, ak) for qk, vk, ak in zip(q, d1, d2, strict=True)])
    rotor = drive.reflected_rotor_inertia_kgm2
    a = a - gravity + rotor * d1
    b = b - gravity + rotor * d2
    c = gravity if balancer is None else gravity - balancer.torque_nm(q)
    for x in (a, b, c):
        x.setflags(write=False)  # shared by every later call with the same path
    return a, b, c


def free_torque_nm(
    drive: DriveParameters,
    max_torque_nm: np.ndarray,
    joint_speed_rad_s: np.ndarray,
    torque_margin: float = TORQUE_MARGIN,
) -> np.ndarray:
    """(margin·N·τ_m,max − τ_c − b_v·|q̇|)/(1 + μ): what gravity and the dynamics may use [N·m].

    The reducer's load-dependent loss μ·|τ_load| (robots/chain/drive.py ``gear_loss``) rides on
    the rigid-body torque the bound is written for, so |τ_load| ≤ this value keeps
    (1 + μ)·|τ_load| + friction within the margin (exact when the motor drives the load, on the
    safe side when the load drives the motor and the loss lowers the motor torque).

    Args:
        joint_speed_rad_s: the largest |q̇| the motion may reach, per joint [rad/s]. Shape
            (..., n_joints).
    """
    if not 0.0 < torque_margin <= 1.0:
        raise ValueError(f"torque_margin must be in (0, 1], got {torque_margin!r}")
    return (
        torque_margin * np.asarray(max_torque_nm, dtype=float)
        - drive.coulomb_friction_nm
        - drive.viscous_friction_nms_per_rad * np.abs(joint_speed_rad_s)
    ) / (1.0 + drive.gear_loss_coefficient)


def joint_line_limits(
    robot,
    q_start: np.ndarray,
    q_target: np.ndarray,
    max_velocity_rad_s: np.ndarray,
    torque_margin: float = TORQUE_MARGIN,
) -> tuple[float, float]:
    """Path speed V and acceleration A of a joint move q = q_start + s·u, s ∈ [0, 1].

    A phase-synchronised move from rest stays on the line with q̇ = u·ṡ, q̈ = u·s̈, so its
    torque is τ = a·s̈ + b·ṡ² + c + τ_f with a = (M + N²J_m)·u, b = C(q, u)·u, c = g − τ_bal
    (:func:`path_torque_coefficients` with q″ = 0). For |s̈| ≤ A and ṡ ≤ V it stays within
    ±margin·N·τ_m,max at every one of JOINT_LINE_SAMPLES configurations of the line iff, per
    joint,

        |a|·A + max(b·V², 0) + c + τ_c + b_v·|u|·V ≤ margin·τ_max
        |a|·A − min(b·V², 0) − c + τ_c + b_v·|u|·V ≤ margin·τ_max             (★★)

    and A·|u_j| stays within the mechanical cap. V is the top speed max_velocity/|u| or a
    fraction of it (:data:`_LINE_SPEED_FRACTIONS`), whichever gives the shortest
    acceleration-limited rest-to-rest time 1/V + V/A (2/√A if the move never reaches V).

    Args:
        robot: the robot (Robot from robots.model.robot), with its tool.
        q_start, q_target: the line's ends [rad]. Shape (n_joints,).
        max_velocity_rad_s: joint speed limits in force (× Override) [rad/s].
        torque_margin: share of the torque limit that may be used, in (0, 1].

    Returns:
        (V [1/s], A [1/s²]) of the path parameter s; (inf, inf) for a move of length zero.

    Raises:
        ParameterFileError: holding the arm and tool somewhere on the line takes more than
            ``torque_margin``·τ_max (a tool too heavy for the robot).
    """
    u = np.asarray(q_target, dtype=float) - np.asarray(q_start, dtype=float)
    moving = np.abs(u) > 1e-12
    if not np.any(moving):
        return math.inf, math.inf
    lam = np.linspace(0.0, 1.0, JOINT_LINE_SAMPLES)[:, None]
    q = np.asarray(q_start, dtype=float) + lam * u
    uu = np.broadcast_to(u, q.shape)
    a, b, c = path_torque_coefficients(
        robot.pin_model, robot.drive, robot.balancer, q, uu, np.zeros_like(q)
    )
    cap = np.asarray(robot.mechanical_limits.max_acceleration_rad_s2, dtype=float)
    a_cap = float(np.min(cap[moving] / np.abs(u[moving])))
    v_top = float(np.min(np.asarray(max_velocity_rad_s, dtype=float)[moving] / np.abs(u[moving])))
    v = v_top * _LINE_SPEED_FRACTIONS  # (nv,)
    tau_max = np.asarray(robot.mechanical_limits.max_torque_nm, dtype=float)
    free = free_torque_nm(robot.drive, tau_max, v[:, None] * u[None, :], torque_margin)
    hold = np.min(free[-1][None, :] - np.abs(c), axis=1)  # v → 0: holding and Coulomb only
    if np.min(free[-1][None, :] - np.abs(c)) <= 0.0:
        worst = int(np.argmin(hold))
        raise ParameterFileError(
            f"holding the arm and tool at q = {np.round(q[worst], 3).tolist()} rad needs more "
            f"than {torque_margin:g} x the torque limits {np.round(tau_max).tolist()} N*m"
        )
    bv2 = b[None, :, :] * (v * v)[:, None, None]  # (nv, n_q, dof)
    room = np.minimum(
        free[:, None, :] - np.maximum(bv2, 0.0) - c[None],
        free[:, None, :] + np.minimum(bv2, 0.0) + c[None],
    )
    abs_a = np.abs(a)[None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(abs_a > 1e-12, room / abs_a, np.where(room >= 0.0, np.inf, 0.0))
    acc = np.minimum(np.maximum(np.min(ratio, axis=(1, 2)), 0.0), a_cap)  # (nv,)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(v * v <= acc, 1.0 / v + v / acc, 2.0 / np.sqrt(acc))
    t = np.where(acc > 0.0, t, np.inf)
    k = int(np.argmin(t))  # the first minimum: the highest speed among equals
    if not math.isfinite(float(t[k])):
        raise ParameterFileError(
            f"no torque left to accelerate along the joint line {np.round(u, 3).tolist()} rad"
        )
    return float(v[k]), float(acc[k])


def single_axis_accelerations(
    robot, q_path: np.ndarray, max_velocity_rad_s: np.ndarray, torque_margin: float = TORQUE_MARGIN
) -> np.ndarray:
    """Each axis alone, the others at rest: min over ``q_path`` of (free torque − |g − τ_bal|)
    / (M_jj + N²J_m) [rad/s²], capped by the mechanical cap. Shape (n_joints,).

    Not a bound on combined motion (coupling can add or take torque): the scale of a linear
    move's joint acceleration limits, whose torque is bounded along the path itself
    (:class:`PathTorque`), and of its jerk limits (that acceleration / the ramp time).
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    n = robot.dof
    eye = np.eye(n)
    cap = np.asarray(robot.mechanical_limits.max_acceleration_rad_s2, dtype=float)
    free = free_torque_nm(
        robot.drive, robot.mechanical_limits.max_torque_nm, max_velocity_rad_s, torque_margin
    )
    out = cap.copy()
    for j in range(n):
        d1 = np.broadcast_to(eye[j], q_path.shape)
        a, _, c = path_torque_coefficients(
            robot.pin_model, robot.drive, robot.balancer, q_path, d1, np.zeros_like(q_path)
        )
        room = np.min((free[j] - np.abs(c[:, j])) / np.abs(a[:, j]))
        out[j] = min(cap[j], max(float(room), 1e-3 * cap[j]))
    return out


@dataclass(frozen=True, eq=False)
class PathTorque:
    """The torque bound of one geometric path q(s), as a second-order constraint on (s̈, ṡ²).

    lower ≤ a(s)·s̈ + b(s)·ṡ² ≤ upper at every s, with upper = k·(F − c), lower = −k·(F + c),
    F = margin·τ_max − τ_c − b_v·v_max the torque left after friction at the joint's top speed
    (× Override), c = g − τ_bal and k = Acc/100 (AccSet scales the dynamic torque budget, so
    Acc 50 % halves the acceleration a torque-bound move may use). Coefficients are kept at
    the grid ``s`` (the path's IK knots) and interpolated linearly between them.

    Attributes:
        s: grid of the path parameter [path units]. Shape (n,).
        a, b: coefficients [N·m per path acceleration, per path speed²]. Shape (n, n_joints).
        lower, upper: allowed range of a·s̈ + b·ṡ² [N·m]. Shape (n, n_joints).
    """

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def of_path(
        cls,
        robot,
        s: np.ndarray,
        q: np.ndarray,
        dq_ds: np.ndarray,
        d2q_ds2: np.ndarray,
        max_velocity_rad_s: np.ndarray,
        acc_share: float = 1.0,
        torque_margin: float = TORQUE_MARGIN,
    ) -> PathTorque:
        """The bound on the samples ``s`` of a path (arrays as for
        :func:`path_torque_coefficients`); ``acc_share`` = Acc/100.

        Raises:
            ParameterFileError: holding the arm somewhere on the path needs more than the
                torque left after friction (a tool too heavy).
        """
        a, b, c = path_torque_coefficients(
            robot.pin_model, robot.drive, robot.balancer, q, dq_ds, d2q_ds2
        )
        free = free_torque_nm(
            robot.drive, robot.mechanical_limits.max_torque_nm, max_velocity_rad_s, torque_margin
        )
        upper, lower = acc_share * (free - c), -acc_share * (free + c)
        if np.any(upper <= 0.0) or np.any(lower >= 0.0):
            k = int(np.argmin(np.minimum(upper, -lower)) // robot.dof)
            raise ParameterFileError(
                f"holding the arm and tool at q = {np.round(q[k], 3).tolist()} rad needs more "
                f"than {torque_margin:g} x the torque limits"
            )
        return cls(np.asarray(s, dtype=float), a, b, lower, upper)

    def __post_init__(self) -> None:
        # (a, b, lower, upper) side by side, and their steps and the grid's steps per interval:
        # the planner interpolates them ~100 times per move at ~1000 samples each, and one
        # gather of the stacked rows costs a quarter of four (the same doubles: x[i+1] - x[i]
        # and s[i+1] - s[i] are the subtractions the interpolation made before).
        # Kept flat, (n - 1, 4·n_joints): a gather of 2-D rows costs ~60 % of one of (4, n_joints)
        # blocks.
        rows = np.stack([self.a, self.b, self.lower, self.upper], axis=1)  # (n, 4, n_joints)
        flat = rows.reshape(len(rows), -1)
        object.__setattr__(self, "_rows", flat[:-1])
        object.__setattr__(self, "_steps", flat[1:] - flat[:-1])
        object.__setattr__(self, "_ds", self.s[1:] - self.s[:-1])
        # :meth:`ratio_bound`'s constants per interval: inside it |a|, |b| are at most their
        # larger end value and upper, −lower at least their smaller one (all are linear there)
        a_top = np.maximum(np.abs(self.a[:-1]), np.abs(self.a[1:]))
        b_top = np.maximum(np.abs(self.b[:-1]), np.abs(self.b[1:]))
        room = np.minimum(
            np.minimum(self.upper[:-1], self.upper[1:]),
            np.minimum(-self.lower[:-1], -self.lower[1:]),
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            object.__setattr__(self, "_a_share", np.max(a_top / room, axis=1))
            object.__setattr__(self, "_b_share", np.max(b_top / room, axis=1))

    def at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(a, b, lower, upper) interpolated at ``s``. Each shape (len(s), n_joints)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        w = np.clip((s - self.s[i]) / self._ds.take(i), 0.0, 1.0)[:, None]
        out = self._rows.take(i, axis=0)
        out += w * self._steps.take(i, axis=0)
        out = out.reshape(len(s), 4, -1)
        return out[:, 0], out[:, 1], out[:, 2], out[:, 3]

    def ratio(self, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray) -> float:
        """Largest (a·s̈ + b·ṡ²)/bound over the samples and joints: ≤ 1 keeps the torque
        bound; a profile run c times slower scales it by 1/c²."""
        a, b, lower, upper = self.at(s)
        dyn = a * np.asarray(sdd)[:, None] + b * (np.asarray(sd) ** 2)[:, None]
        # the bound of each sign, then one division (the quotients of dividing by both)
        return float(np.max(dyn / np.where(dyn >= 0.0, upper, lower), initial=0.0))

    def ratio_bound(self, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray) -> np.ndarray:
        """An upper bound of each sample's largest ratio of :meth:`ratio`, from two numbers
        per interval: |a·s̈ + b·ṡ²|/bound ≤ (|a|/room)·|s̈| + (|b|/room)·ṡ² per joint, each
        share at most its largest over the interval's joints (room = min(upper, −lower) at
        its smaller end). Shape (len(s),); NaN where a bound is degenerate (zero room)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        i = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.s) - 2)
        with np.errstate(invalid="ignore"):
            return self._a_share.take(i) * np.abs(sdd) + self._b_share.take(i) * np.square(sd)

    def ratio_above(self, s: np.ndarray, sd: np.ndarray, sdd: np.ndarray, floor: float) -> float:
        """:meth:`ratio` where it reaches ``floor``, and at most ``ratio`` (so below
        ``floor``) where it does not: the exact ratio of the samples whose
        :meth:`ratio_bound` reaches ``floor`` (less 1e-9 of it, for the bound's rounding), so
        the same double as :meth:`ratio` whenever that is ≥ ``floor``. A check that needs the
        ratio only where it could exceed ``floor`` (another limit already asks as much)
        evaluates a few samples instead of all."""
        s, sd, sdd = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (s, sd, sdd))
        keep = ~(self.ratio_bound(s, sd, sdd) < floor * (1.0 - 1e-9))  # NaN: kept
        if not np.any(keep):
            return 0.0
        return self.ratio(s[keep], sd[keep], sdd[keep])

    def room(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(|a|, |b|, min(upper, −lower)) at ``s``: |a|·|s̈| + |b|·ṡ² ≤ room is sufficient."""
        a, b, lower, upper = self.at(s)
        return np.abs(a), np.abs(b), np.minimum(upper, -lower)
