# SPDX-License-Identifier: Apache-2.0
"""Posture-stabilizing feedback gains under a varying vertical force (paper Sec. III, VII,
VIII-B; Eq. 13-28, Fig. 16), for one horizontal axis of the inverted pendulum.

Sign convention (the paper's Eq. 15): the moment ``M_pend`` (Nm) *accelerates* the pendulum,

    x'' = (g + z''_pend) / h * x + M_pend / (h m_pend),

and every gain here is a gain of Eq. 1 in that convention, ``M = K_x x + K_v x'`` with K_x in N
(Nm per m) and K_v in N s (Nm per m/s). A restoring moment therefore has the sign opposite to
the error, so stabilizing gains are *negative* (e.g. ``K_x < -m (g + z'')``). This is the
opposite sign of :mod:`gait.lipm`, whose moments are ground-reaction (ZMP) moments
``M_zmp = m g dp`` with ``x'' = w0^2 x - M_zmp / (m h)``: ``M_pend = -M_zmp`` and the gains here
are the negatives of :func:`gait.lipm.critical_damping_gains` and :func:`gait.lipm.dcm_gain`.

Discrete time (Eq. 16) uses an exact zero-order hold per tick: ``z''`` and ``M_pend`` are held
over each tick of ``dt_s``. The divergent component at the gait's end ``N`` predicted from the
state at tick ``j`` is ``q_N = r(j) . x_j`` with the row ``r(j) = (0 1) Gamma_cyc^{-1}
phi(N, j)`` (Eq. 19-21); all rows of a gait come from one backward sweep, so a gait's gains
cost O(N).

What Eq. 27 achieves: it makes ``q_N`` predicted after each tick ``alpha'(k) = alpha(k)
e^{-lambda dT}`` times the one predicted before it. Dividing ``q_N`` by the x-entry of its
row gives a time-varying divergent component in metres, ``q~(k) = r(k) . x_k / r(k)_x``
(for the LIPM exactly ``x + x'/w0``); under Eq. 27 it decays exactly as ``e^{-lambda k dT}``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from gait.lipm import GRAVITY_M_S2, PdGains, critical_damping_gains, natural_frequency

__all__ = [
    "CyclicBasis",
    "GainSchedule",
    "VariableGains",
    "critical_damping_pend_gains",
    "cycle_transition",
    "cyclic_basis",
    "dcm_stabilizing_moment",
    "divergent_gains_from_pd",
    "divergent_rows",
    "divergent_split",
    "fixed_gains",
    "gait_variable_gains",
    "holding_gains",
    "holding_moment",
    "holding_ratio",
    "jumping_pendulum_summary",
    "jumping_vertical_profile",
    "pd_gains_from_dcm_gain",
    "simulate_jumping_pendulum",
    "transition_matrices",
    "transitions_to_end",
    "variable_gains",
]

# below this |a dT^2| the zero-order hold uses its Taylor series (exact at 0: flight)
_SERIES_LIMIT = 1e-6


# --- Eq. 13-14: the divergent component of the LIPM ------------------------------------------

def divergent_split(x_m, xdot_m_s, omega0: float):
    """Eq. 13: the converging and diverging components ``(p, q)`` (m) of the pendulum,
    ``p = x - x'/w0``, ``q = x + x'/w0``, with ``omega0`` in rad/s. Free LIPM: ``p' = -w0 p``,
    ``q' = w0 q``.

    Reference form of Eq. 13 (used by the tests as an independent check of the Eq. 14 gains,
    :func:`pd_gains_from_dcm_gain` and :func:`divergent_gains_from_pd`, on RK4 states)."""
    if omega0 <= 0:
        raise ValueError(f"omega0 must be > 0, got {omega0!r}")
    x, v = np.asarray(x_m, float), np.asarray(xdot_m_s, float)
    return x - v / omega0, x + v / omega0


def dcm_stabilizing_moment(k_q_n: float, q_m):
    """Eq. 14: ``M_stab = K_q q`` (Nm), K_q in N (Nm per m); negative K_q stabilizes here.

    Reference form of Eq. 14 (used by the tests as an independent check of
    :func:`pd_gains_from_dcm_gain`: the same moment written on ``q``)."""
    return k_q_n * np.asarray(q_m, float)


def pd_gains_from_dcm_gain(k_q_n: float, omega0: float) -> PdGains:
    """Eq. 14 as an Eq. 1 PD: ``K_q q = K_q x + (K_q / w0) x'``, so ``K_x = K_q``,
    ``K_v = K_q / w0``.

    On the LIPM (Eq. 15 with z'' = 0), ``q' = w0 q + M / (m h w0)`` and
    ``p' = -w0 p - M / (m h w0)``, so ``M = K_q q`` makes q decay at
    ``rate = -w0 (1 + K_q / (m g))`` (``K_q = -m g (1 + rate / w0)``, the negative of
    :func:`gait.lipm.dcm_gain`) while p keeps its natural rate ``w0``; critical damping
    (both at ``w0``) is ``K_q = -2 m g``, i.e. ``K_x = -2 m g``, ``K_v = -2 m g / w0``.

    Reference form of Eq. 14 as an Eq. 1 PD (used by the tests as an independent check that
    :func:`critical_damping_pend_gains` at ``w0`` is pure divergent-component feedback, and
    of the decay rate of ``q`` on an RK4 pendulum).
    """
    if omega0 <= 0:
        raise ValueError(f"omega0 must be > 0, got {omega0!r}")
    return PdGains(k_x=k_q_n, k_v=k_q_n / omega0)


def divergent_gains_from_pd(gains: PdGains, omega0: float) -> tuple[float, float]:
    """Write a PD ``M = K_x x + K_v x'`` as ``M = K_p p + K_q q`` (Eq. 13):
    ``K_p = (K_x - w0 K_v) / 2``, ``K_q = (K_x + w0 K_v) / 2`` (both in N).

    A PD is a pure Eq. 14 feedback (``K_p = 0``) iff ``K_x = w0 K_v``; the critically damped
    PD at ``wn`` (:func:`critical_damping_pend_gains`) has ``K_p = -m h (w0 - wn)^2 / 2`` and
    ``K_q = -m h (w0 + wn)^2 / 2``, which is pure ``K_q = -2 m g`` only for ``wn = w0``.

    Reference form of Eq. 13 applied to the gains (used by the tests as an independent check
    of :func:`critical_damping_pend_gains`' split into ``K_p`` and ``K_q``).
    """
    if omega0 <= 0:
        raise ValueError(f"omega0 must be > 0, got {omega0!r}")
    return 0.5 * (gains.k_x - omega0 * gains.k_v), 0.5 * (gains.k_x + omega0 * gains.k_v)


def critical_damping_pend_gains(mass_kg: float, height_m: float,
                                closed_loop_omega_rad_s: float,
                                gravity_m_s2: float = GRAVITY_M_S2) -> PdGains:
    """The LIPM's critically damped PD in Eq. 15's sign: ``K_x = -m h (w0^2 + wn^2)`` (N),
    ``K_v = -2 m h wn`` (N s), giving ``x'' + 2 wn x' + wn^2 x = 0`` (the negatives of
    :func:`gait.lipm.critical_damping_gains`)."""
    _check_positive(mass_kg=mass_kg, height_m=height_m,
                    closed_loop_omega_rad_s=closed_loop_omega_rad_s)
    ground = critical_damping_gains(mass_kg, height_m, closed_loop_omega_rad_s, gravity_m_s2)
    return PdGains(k_x=-ground.k_x, k_v=-ground.k_v)


# --- Eq. 16: discrete time -------------------------------------------------------------------

def transition_matrices(zdd_m_s2, height_m: float, mass_kg: float, dt_s: float,
                        g: float = GRAVITY_M_S2) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 16: ``x_{k+1} = A(k) x_k + B(k) M_pend(k)`` for ``x = (x (m), x' (m/s))``.

    Exact zero-order hold of Eq. 15 over each tick with ``a = (g + z''(k)) / h`` (1/s^2) and
    ``M_pend`` (Nm) held, ``w = sqrt(|a|)``:

    * ``a > 0`` (stance): ``A = [[ch, sh/w], [w sh, ch]]``, ``B = [(ch - 1)/a, sh/w] / (m h)``
      with ``ch, sh = cosh, sinh(w dT)``;
    * ``a = 0`` (flight): the double integrator ``A = [[1, dT], [0, 1]]``,
      ``B = [dT^2/2, dT] / (m h)``;
    * ``a < 0`` (pulled down faster than g): ``A = [[c, s/w], [-w s, c]]``,
      ``B = [(1 - c)/w^2, s/w] / (m h)`` with ``c, s = cos, sin(w dT)``.

    For ``|a| dT^2 < 1e-6`` the Taylor series is used (exact at a = 0, and accurate to
    ~1e-13 otherwise) to avoid cancellation.

    Args:
        zdd_m_s2: (N,) vertical acceleration z''_pend of each tick (m/s^2).
        height_m: pendulum height h (m); mass_kg: pendulum mass m_pend (kg); dt_s: tick (s).

    Returns:
        A (N, 2, 2), B (N, 2) (B in (m, m/s) per Nm).
    """
    _check_positive(height_m=height_m, mass_kg=mass_kg, dt_s=dt_s)
    zdd = np.atleast_1d(np.asarray(zdd_m_s2, dtype=float))
    if zdd.ndim != 1 or not np.all(np.isfinite(zdd)):
        raise ValueError("zdd_m_s2 must be a finite 1-D array")
    a = (g + zdd) / height_m
    s = a * dt_s**2
    ch, sh, dh = np.empty_like(s), np.empty_like(s), np.empty_like(s)  # C, S, D of s
    pos, neg = s > _SERIES_LIMIT, s < -_SERIES_LIMIT
    small = ~(pos | neg)
    r = np.sqrt(s[pos])
    ch[pos], sh[pos] = np.cosh(r), np.sinh(r) / r
    dh[pos] = (ch[pos] - 1.0) / s[pos]
    r = np.sqrt(-s[neg])
    ch[neg], sh[neg] = np.cos(r), np.sin(r) / r
    dh[neg] = (ch[neg] - 1.0) / s[neg]
    t = s[small]
    ch[small] = 1.0 + t / 2.0 + t * t / 24.0
    sh[small] = 1.0 + t / 6.0 + t * t / 120.0
    dh[small] = 0.5 + t / 24.0 + t * t / 720.0
    A = np.empty((zdd.size, 2, 2))
    A[:, 0, 0] = A[:, 1, 1] = ch
    A[:, 0, 1] = dt_s * sh
    A[:, 1, 0] = a * dt_s * sh
    B = np.stack([dt_s**2 * dh, dt_s * sh], axis=1) / (mass_kg * height_m)
    return A, B


# --- Eq. 17-18: the cyclic gait's eigenbasis -------------------------------------------------

class CyclicBasis(NamedTuple):
    """Eq. 17-18: ``phi`` = A(N_cyc - 1) ... A(0); ``gamma`` its eigenvectors as columns
    (convergent first, ``lambda_1 < 1 < lambda_2``); ``gamma_inv`` maps a state to (p, q).
    Rows of ``gamma_inv`` are scaled so their x-entry is 1 (p, q in metres): for a constant
    height it is exactly Eq. 13's ``[[1, -1/w0], [1, 1/w0]]``."""

    phi: np.ndarray
    gamma: np.ndarray
    gamma_inv: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        """(lambda_1, lambda_2), with ``lambda_1 lambda_2 = 1`` (each det A(k) = 1)."""
        return np.diag(self.gamma_inv @ self.phi @ self.gamma).copy()


def cycle_transition(A: np.ndarray) -> np.ndarray:
    """Eq. 17 (and Eq. 19's ``phi(N, 0)``): the product ``A(N-1) A(N-2) ... A(0)``."""
    A = _check_stack(A)
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    for (a00, a01), (a10, a11) in A.tolist():  # phi <- A(k) phi, in floats (O(N))
        p00, p01, p10, p11 = (a00 * p00 + a01 * p10, a00 * p01 + a01 * p11,
                              a10 * p00 + a11 * p10, a10 * p01 + a11 * p11)
    return np.array([[p00, p01], [p10, p11]])


def cyclic_basis(A_cyc: np.ndarray) -> CyclicBasis:
    """Eq. 17-18 from the transition matrices (N_cyc, 2, 2) of one cycle of the cyclic gait.

    Raises ValueError unless the cycle is hyperbolic (real eigenvalues, one on each side
    of 1), i.e. unless it has a divergent component at all.
    """
    phi = cycle_transition(A_cyc)
    lam, vec = np.linalg.eig(phi)
    if np.any(np.abs(np.imag(lam)) > 1e-12 * np.max(np.abs(lam))):
        raise ValueError(f"cyclic gait has complex eigenvalues {lam!r}: no divergent component")
    lam, vec = np.real(lam), np.real(vec)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    if not lam[0] < 1.0 < lam[1]:
        raise ValueError(f"cyclic gait eigenvalues {lam!r} do not straddle 1")
    gamma_inv = np.linalg.inv(vec)
    for row in gamma_inv:  # scale: x-entry 1 (q in metres) unless it is (nearly) 0
        x_entry = row[0]
        row /= x_entry if abs(x_entry) > 1e-9 * np.linalg.norm(row) else np.linalg.norm(row)
    return CyclicBasis(phi=phi, gamma=np.linalg.inv(gamma_inv), gamma_inv=gamma_inv)


# --- Eq. 19-27: gains that steer the divergent component at the gait's end -------------------

def transitions_to_end(A: np.ndarray) -> np.ndarray:
    """Eq. 19 for every j by one backward sweep: ``out[j] = phi(N, j) = A(N-1) ... A(j)``,
    (N + 1, 2, 2), with ``out[N] = I``.

    Reference form of Eq. 19 with the full matrices (used by the tests, beside
    :func:`divergent_rows`, against the brute-force products; the gains use
    :func:`divergent_rows`' sweep of the one row they need)."""
    A = _check_stack(A)
    out = np.empty((A.shape[0] + 1, 2, 2))
    out[-1] = np.eye(2)
    for j in range(A.shape[0] - 1, -1, -1):
        out[j] = out[j + 1] @ A[j]
    return out


def divergent_rows(A: np.ndarray, gamma_cyc_inv: np.ndarray) -> np.ndarray:
    """``r(j) = (0 1) Gamma_cyc^{-1} phi(N, j)`` for j = 0..N, (N + 1, 2): the divergent
    component at N predicted from the state at j is ``r(j) . x_j`` (Eq. 21, m).

    One backward sweep on the row, ``r(j) = r(j+1) A(j)`` (2-vector times 2x2: O(N))."""
    A = _check_stack(A)
    n = A.shape[0]
    rows = np.empty((n + 1, 2))
    r0, r1 = (float(v) for v in np.asarray(gamma_cyc_inv, float)[1])
    rows[n] = r0, r1
    a = A.tolist()
    for j in range(n - 1, -1, -1):
        (a00, a01), (a10, a11) = a[j]
        r0, r1 = r0 * a00 + r1 * a10, r0 * a01 + r1 * a11
        rows[j] = r0, r1
    return rows


def holding_ratio(rows: np.ndarray) -> np.ndarray:
    """Eq. 24, alpha(k) for k = 0..N-1: the predicted divergent component at N from the
    state (1, 0) at k+1 over that from (1, 0) at k (the state "held" for one tick).

    ``alpha = 1`` in flight ((1, 0) stays put in a double integrator) and about
    ``e^{-w dT}`` in stance."""
    rows = np.asarray(rows, float)
    return rows[1:, 0] / rows[:-1, 0]


def _ratio_gains(rows: np.ndarray, B: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """Gain rows G(k) (N, 2) with ``r(k+1) . (A x + B G x) = ratio(k) r(k) . x`` (Eq. 25-27)."""
    rows, B = np.asarray(rows, float), np.asarray(B, float)
    if B.shape != (rows.shape[0] - 1, 2):
        raise ValueError(f"B must be ({rows.shape[0] - 1}, 2), got {B.shape}")
    sensitivity = np.einsum("ki,ki->k", rows[1:], B)  # (0 1) Gamma^-1 phi(N, k+1) B(k)
    if not np.all(np.abs(sensitivity) > 0):
        raise ValueError("a tick's moment has no effect on the divergent component at N")
    return ((np.asarray(ratio, float) - 1.0) / sensitivity)[:, None] * rows[:-1]


def holding_gains(rows: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Eq. 25 as gains (N, 2): ``M_hold(k) = G(k) . x_k`` = ``(q_N^{k+1} - q_N^k) /
    ((0 1) Gamma^-1 phi(N, k+1) B(k))`` with ``q_N^{k+1} = alpha(k) q_N^k``, the moment that
    leaves the predicted divergent component at N as if the state had been held for the
    tick (exactly so for a state (x, 0)).

    Reference form of Eq. 25 (used by the tests as an independent check of Eq. 26-27's
    :func:`variable_gains`: ``q_N`` under them is ``e^{-lambda dT}`` times ``q_N`` under these)."""
    return _ratio_gains(rows, B, holding_ratio(rows))


def holding_moment(rows: np.ndarray, B: np.ndarray, k: int, state) -> float:
    """Eq. 25 (Nm) at tick ``k`` for the state ``(x (m), x' (m/s))``.

    Reference form of Eq. 25 at one tick (used by the tests, against a propagation of the
    pendulum, as the check of Eq. 25 itself and of :func:`holding_gains`)."""
    r = np.asarray(rows, float)
    g = _ratio_gains(r[k:k + 2], np.asarray(B, float)[k:k + 1], holding_ratio(r[k:k + 2]))
    return float(g[0] @ np.asarray(state, float))


class GainSchedule(NamedTuple):
    """Gains of Eq. 1 per tick, ``M = k_x x + k_v x'``: k_x (N,) in N, k_v (N,) in N s."""

    k_x: np.ndarray
    k_v: np.ndarray


class VariableGains(NamedTuple):
    """Eq. 27's gains per tick (k_x in N, k_v in N s; Eq. 15's sign), with alpha (Eq. 24),
    alpha' (Eq. 26) and the divergent rows r(j) (N + 1, 2) they came from."""

    k_x: np.ndarray
    k_v: np.ndarray
    alpha: np.ndarray
    alpha_prime: np.ndarray
    rows: np.ndarray


def variable_gains(A: np.ndarray, B: np.ndarray, gamma_cyc_inv: np.ndarray,
                   convergence_rate_rad_s: float, dt_s: float) -> VariableGains:
    """Eq. 26-27: ``M_stab(k) = (alpha' - 1) / ((0 1) Gamma^-1 phi(N, k+1) B(k)) *
    (0 1) Gamma^-1 phi(N, k) x_k`` with ``alpha' = alpha e^{-lambda dT}``, as K_x, K_v.

    Near N: when the cyclic gait's divergent row is a left eigenvector of every A(k) (the
    current and cyclic gaits both at one constant height) the gains are constant right up
    to N - 1, equal to the pure Eq. 14 feedback ``K_x = w0 K_v = K_q``, with
    ``K_q -> -m g (1 + lambda / w0)`` as dT -> 0. Otherwise they bend over the last part of
    the gait towards the cyclic gait's direction (e.g. 0.5 s at constant height into a cyclic
    gait with z'' = 3 m/s^2: K_x -771 -> -810 N). For a periodic gait whose cycle is its own
    cyclic gait, ``r(0)`` is ``lambda_2 r(N)``, so the gains repeat continuously cycle to cycle.

    Args:
        A, B: the current gait's (N, 2, 2), (N, 2) of Eq. 16, N = its end.
        gamma_cyc_inv: the cyclic gait's Eq. 18 basis (:func:`cyclic_basis`).
        convergence_rate_rad_s: lambda (1/s), the decay rate of the divergent component.
        dt_s: the tick dT (s).
    """
    if convergence_rate_rad_s < 0:
        raise ValueError(f"convergence rate must be >= 0, got {convergence_rate_rad_s!r}")
    _check_positive(dt_s=dt_s)
    rows = divergent_rows(A, gamma_cyc_inv)
    alpha = holding_ratio(rows)
    alpha_prime = alpha * math.exp(-convergence_rate_rad_s * dt_s)
    g = _ratio_gains(rows, B, alpha_prime)
    return VariableGains(k_x=g[:, 0], k_v=g[:, 1], alpha=alpha, alpha_prime=alpha_prime,
                         rows=rows)


def gait_variable_gains(zdd_m_s2, height_m: float, mass_kg: float, dt_s: float,
                        convergence_rate_rad_s: float, zdd_cyclic_m_s2=None,
                        g: float = GRAVITY_M_S2) -> VariableGains:
    """Eq. 16-27 for a whole gait: the current gait's ``z''`` per tick (its end is N) and the
    cyclic gait's (one cycle; by default the current gait itself)."""
    A, B = transition_matrices(zdd_m_s2, height_m, mass_kg, dt_s, g)
    if zdd_cyclic_m_s2 is None:
        A_cyc = A
    else:
        A_cyc, _ = transition_matrices(zdd_cyclic_m_s2, height_m, mass_kg, dt_s, g)
    basis = cyclic_basis(A_cyc)
    return variable_gains(A, B, basis.gamma_inv, convergence_rate_rad_s, dt_s)


# --- Eq. 28: the fixed-gain comparison -------------------------------------------------------

def fixed_gains(zdd_m_s2, mass_kg: float, height_m: float, closed_loop_omega_rad_s: float,
                g: float = GRAVITY_M_S2) -> GainSchedule:
    """Eq. 28, ``M_stab = (K_x^fix - z''/g) x + K_v^fix x'``, read dimensionally.

    As printed, ``z''/g`` (dimensionless) is subtracted from a gain in N; the reading taken
    here measures Eq. 28's gains in units of the weight ``m g``, i.e.
    ``K_x(k) = K_x^fix - m g (z''(k) / g) = K_x^fix - m z''(k)`` and ``K_v = K_v^fix``, with
    ``K^fix`` the LIPM's critically damped PD at the nominal ``w0 = sqrt(g/h)``
    (:func:`critical_damping_pend_gains` at ``wn``). Why: the ``- m z''`` term (the
    printed minus sign fits Eq. 15's convention, where gains are negative) cancels exactly
    the extra destabilizing term ``m z'' x`` of Eq. 15, so the continuous closed loop is
    ``x'' + 2 wn x' + wn^2 x = 0`` whatever ``z''`` is, including flight (``g + z'' = 0``,
    where ``K_x = -m h wn^2``). It is the natural "fixed gain plus vertical-acceleration
    compensation" design the paper compares against, and K_v stays constant as in Fig. 16.

    Returns:
        (k_x (N,) in N, k_v (N,) in N s), Eq. 15's sign.
    """
    zdd = np.atleast_1d(np.asarray(zdd_m_s2, dtype=float))
    pd = critical_damping_pend_gains(mass_kg, height_m, closed_loop_omega_rad_s, g)
    return GainSchedule(k_x=pd.k_x - mass_kg * zdd, k_v=np.full(zdd.shape, pd.k_v))


# --- Fig. 16: an inverted pendulum jumping vertically ----------------------------------------

def jumping_vertical_profile(t_s, stance_s: float = 0.4, flight_s: float = 0.2,
                             g: float = GRAVITY_M_S2) -> np.ndarray:
    """The vertical force per unit mass ``g + z''`` (m/s^2) of a periodic jump, each cycle
    starting at touchdown: a half sine ``F sin(pi t / T_stance)`` during stance and 0 in
    flight, with ``F = pi g (T_stance + T_flight) / (2 T_stance)`` so that its mean over a
    cycle is g (the vertical velocity returns after each cycle). Continuous, zero at touchdown
    and lift-off; with the defaults the peak is 2.36 g."""
    _check_positive(stance_s=stance_s)
    if flight_s < 0:
        raise ValueError(f"flight_s must be >= 0, got {flight_s!r}")
    period = stance_s + flight_s
    phase = np.mod(np.asarray(t_s, dtype=float), period)
    peak = math.pi * g * period / (2.0 * stance_s)
    stance = phase < stance_s
    return np.where(stance, peak * np.sin(math.pi * np.minimum(phase, stance_s) / stance_s), 0.0)


def simulate_jumping_pendulum(*, height_m: float = 0.8, mass_kg: float = 50.0,
                              stance_s: float = 0.4, flight_s: float = 0.2, n_cycles: int = 5,
                              dt_s: float = 1e-3, x0_m: float = 0.1, xdot0_m_s: float = 0.5,
                              convergence_rate_rad_s: float | None = None,
                              fixed_closed_loop_omega_rad_s: float | None = None,
                              substeps: int = 8, g: float = GRAVITY_M_S2) -> dict:
    """Fig. 16 (Sec. VIII-B): a pendulum jumping vertically (:func:`jumping_vertical_profile`,
    starting at touchdown) with an initial error ``(x0_m, xdot0_m_s)``, stabilized twice:

    * ``_variable``: Eq. 27 gains; the current gait is the current jump cycle (N = its end)
      and the cyclic gait is the same cycle, lambda = ``convergence_rate_rad_s`` (default
      w0 = sqrt(g/h): at constant height both methods are then the same critically damped
      PD, so only the treatment of the varying vertical force differs);
    * ``_fixed``: Eq. 28 gains (:func:`fixed_gains`), critically damped at
      ``fixed_closed_loop_omega_rad_s`` (default w0 = sqrt(g/h)).

    The controller models each tick with ``z''`` sampled at the tick's midpoint (Eq. 16); the
    plant is Eq. 15 with the continuous profile and ``M_pend`` held over the tick, integrated
    by RK4 with ``substeps`` per tick, so it is not the controller's A(k), B(k).

    Returns:
        A log, plain numpy arrays sampled at each tick's start: ``time_s``, ``fz_over_m``
        (g + z'', m/s^2), ``in_flight`` (bool), and for each method suffix ``_variable`` /
        ``_fixed``: ``x_pend_m``, ``xdot_pend_m_s``, ``m_pend_nm`` (held over the tick),
        ``f_pend_n`` (horizontal force m x''), ``k_x`` (N), ``k_v`` (N s).
    """
    _check_positive(height_m=height_m, mass_kg=mass_kg, dt_s=dt_s)
    if n_cycles < 1 or substeps < 1:
        raise ValueError("n_cycles and substeps must be >= 1")
    period = stance_s + flight_s
    n_cycle = round(period / dt_s)
    if n_cycle < 2 or abs(n_cycle * dt_s - period) > 1e-9 * max(period, 1.0):
        raise ValueError(f"the cycle ({period!r} s) must be a whole number (>= 2) of ticks")
    omega0 = natural_frequency(height_m, g)
    wn = omega0 if fixed_closed_loop_omega_rad_s is None else fixed_closed_loop_omega_rad_s
    rate = omega0 if convergence_rate_rad_s is None else convergence_rate_rad_s

    def profile(t):
        return jumping_vertical_profile(t, stance_s, flight_s, g)

    tick_mid = (np.arange(n_cycle) + 0.5) * dt_s
    zdd_cycle = profile(tick_mid) - g
    var = gait_variable_gains(zdd_cycle, height_m, mass_kg, dt_s, rate, g=g)
    fix = fixed_gains(zdd_cycle, mass_kg, height_m, wn, g)

    n = n_cycles * n_cycle
    time_s = np.arange(n) * dt_s
    fz = profile(time_s)
    in_flight = np.mod(time_s, period) >= stance_s - 1e-12
    log = {"time_s": time_s, "fz_over_m": fz, "in_flight": in_flight}
    for name, gains in (("variable", var), ("fixed", fix)):
        k_x, k_v = np.tile(gains.k_x, n_cycles), np.tile(gains.k_v, n_cycles)
        x, v, m = _simulate_pendulum(k_x, k_v, x0_m, xdot0_m_s, dt_s, substeps, height_m,
                                     mass_kg, profile)
        log |= {f"x_pend_m_{name}": x, f"xdot_pend_m_s_{name}": v, f"m_pend_nm_{name}": m,
                f"f_pend_n_{name}": mass_kg * (fz / height_m * x + m / (mass_kg * height_m)),
                f"k_x_{name}": k_x, f"k_v_{name}": k_v}
    return log


def _simulate_pendulum(k_x, k_v, x0, v0, dt, substeps, height, mass, profile):
    """Eq. 15 under ``M = k_x x + k_v x'`` (held per tick), RK4 on the continuous profile."""
    n = len(k_x)
    h = dt / substeps
    t_fine = (np.arange(n)[:, None] * dt + np.arange(2 * substeps + 1)[None, :] * (h / 2))
    a = (profile(t_fine) / height).tolist()  # (g + z'') / h at every RK4 stage time
    xs, vs, ms = np.empty(n), np.empty(n), np.empty(n)
    x, v, inv_mh = float(x0), float(v0), 1.0 / (mass * height)
    kx, kv = np.asarray(k_x, float).tolist(), np.asarray(k_v, float).tolist()
    for k in range(n):
        m = kx[k] * x + kv[k] * v
        xs[k], vs[k], ms[k] = x, v, m
        u, ak = m * inv_mh, a[k]
        for i in range(substeps):
            a0, a1, a2 = ak[2 * i], ak[2 * i + 1], ak[2 * i + 2]
            k1x, k1v = v, a0 * x + u
            k2x, k2v = v + h / 2 * k1v, a1 * (x + h / 2 * k1x) + u
            k3x, k3v = v + h / 2 * k2v, a1 * (x + h / 2 * k2x) + u
            k4x, k4v = v + h * k3v, a2 * (x + h * k3x) + u
            x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return xs, vs, ms


def jumping_pendulum_summary(log: dict) -> dict:
    """Plain-float findings of a :func:`simulate_jumping_pendulum` log (Fig. 16), per method
    suffix ``_variable`` / ``_fixed``:

    * ``x0_m``, ``final_abs_x_m`` (last sample), ``last_cycle_max_abs_x_m``;
    * ``peak_abs_m_pend_nm``, ``m_pend_total_variation_nm`` (sum of |tick-to-tick change|);
    * ``k_x_force_corr``: correlation of ``-K_x`` (the restoring stiffness; gains are negative
      in Eq. 15's sign) with ``g + z''`` over the run;
    * ``k_v_stance_mean_abs``, ``k_v_flight_mean_abs`` (N s) and their ratio
      ``k_v_flight_over_stance``;
    * ``m_pend_stance_sign``: sign of the mean M_pend over the first stance;
      ``m_pend_flight_min_nm`` / ``m_pend_flight_max_nm``; and
      ``m_pend_flight_against_stance_nm``: the largest flight M_pend of the sign opposite to
      that stance sign (> 0 means M_pend changes sign in flight);
    * ``f_pend_corr_variable_fixed``: correlation of the two horizontal forces.
    """
    fz, flight = np.asarray(log["fz_over_m"]), np.asarray(log["in_flight"], bool)
    stance = ~flight
    first_stance = stance & (np.cumsum(flight) == 0)
    period_ticks = _cycle_ticks(flight)
    out: dict[str, float] = {}
    for name in ("variable", "fixed"):
        x, m = log[f"x_pend_m_{name}"], log[f"m_pend_nm_{name}"]
        k_x, k_v = log[f"k_x_{name}"], log[f"k_v_{name}"]
        sign = float(np.sign(np.mean(m[first_stance])))
        kv_stance = float(np.mean(np.abs(k_v[stance])))
        kv_flight = float(np.mean(np.abs(k_v[flight]))) if flight.any() else math.nan
        out |= {
            f"x0_m_{name}": float(abs(x[0])),
            f"final_abs_x_m_{name}": float(abs(x[-1])),
            f"last_cycle_max_abs_x_m_{name}": float(np.max(np.abs(x[-period_ticks:]))),
            f"peak_abs_m_pend_nm_{name}": float(np.max(np.abs(m))),
            f"m_pend_total_variation_nm_{name}": float(np.sum(np.abs(np.diff(m)))),
            f"k_x_force_corr_{name}": float(np.corrcoef(-k_x, fz)[0, 1]),
            f"k_v_stance_mean_abs_{name}": kv_stance,
            f"k_v_flight_mean_abs_{name}": kv_flight,
            f"k_v_flight_over_stance_{name}": kv_flight / kv_stance,
            f"m_pend_stance_sign_{name}": sign,
            f"m_pend_flight_min_nm_{name}": float(np.min(m[flight])) if flight.any() else math.nan,
            f"m_pend_flight_max_nm_{name}": float(np.max(m[flight])) if flight.any() else math.nan,
            f"m_pend_flight_against_stance_nm_{name}":
                float(np.max(-sign * m[flight])) if flight.any() else math.nan,
        }
    out["f_pend_corr_variable_fixed"] = float(
        np.corrcoef(log["f_pend_n_variable"], log["f_pend_n_fixed"])[0, 1])
    return out


def _cycle_ticks(flight: np.ndarray) -> int:
    """Ticks of one jump cycle, between the first two lift-offs (else the whole log)."""
    lift_offs = np.flatnonzero(~flight[:-1] & flight[1:]) + 1
    return int(lift_offs[1] - lift_offs[0]) if lift_offs.size > 1 else int(flight.size)


# --- checks ----------------------------------------------------------------------------------

def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")


def _check_stack(A) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim != 3 or A.shape[1:] != (2, 2):
        raise ValueError(f"transition matrices must be (N, 2, 2), got {A.shape}")
    return A
