"""Gains of the observers and sliding mode controllers, as validated frozen dataclasses.

Presets: ``paper()`` carries the paper's numbers (section IV); ``tuned()`` what
works at the paper's 10 ms sample time where the printed numbers do not, with
the reason in its docstring.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import GainError
from .model import check_positive

__all__ = ["ObserverGains", "SlidingGains", "SPOGains"]


@dataclass(frozen=True)
class ObserverGains:
    """Sliding state observer of Eq. 4 (corrected; ``docs/physics.md``, "Controller equations as corrected").

    Attributes:
        k1: Switching gain of the position equation [m/s].
        k2: Switching gain of the velocity equation [m/s^2].
        a1: Linear gain of the position equation [1/s].
        a2: Linear gain of the velocity equation [1/s^2].
        eps: Observer boundary layer [m].
    """

    k1: float = 0.12
    k2: float = 2.4
    a1: float = 3.0
    a2: float = 5.0
    eps: float = 0.002

    def __post_init__(self) -> None:
        """Every gain finite and > 0 (``a1``, ``a2`` may be 0)."""
        check_positive(self, "k1", "k2", "a1", "a2", "eps", allow_zero=("a1", "a2"))

    @classmethod
    def paper(cls) -> ObserverGains:
        """The paper's observer: k1 0.12, k2 2.4, a1 3, a2 5, eps 0.002.

        Inside the boundary layer ``L1 = k1/eps + a1 = 63`` and
        ``L2 = k2/eps + a2 = 1205``: poles -31.5 +- 14.6j, stable with forward
        Euler at 10 ms (``|z| = 0.70``).
        """
        return cls()

    @property
    def L1(self) -> float:
        """``k1/eps + a1`` [1/s]: the linear gain inside the boundary layer."""
        return self.k1 / self.eps + self.a1

    @property
    def L2(self) -> float:
        """``k2/eps + a2`` [1/s^2]."""
        return self.k2 / self.eps + self.a2


@dataclass(frozen=True)
class SlidingGains:
    """Sliding surface and reaching law: ``s = e' + c e``, ``s' = -K sat(s / Phi)``.

    Attributes:
        c: Surface slope (control bandwidth) [1/s].
        K: Reaching gain [m/s^2].
        Phi: Boundary layer of the sliding variable [m/s].
    """

    c: float = 20.0
    K: float = 40.0
    Phi: float = 0.4

    def __post_init__(self) -> None:
        """All finite and > 0."""
        check_positive(self, "c", "K", "Phi")

    @classmethod
    def paper(cls) -> SlidingGains:
        """The paper's numbers: c 20, K 40, boundary layer 0.002.

        The paper uses its observer's ``eps = 0.002`` as the control boundary
        layer too. Sampled at ``T = 10 ms`` the reaching law then has
        ``K T / Phi = 200``: far beyond the discrete limit of 2, so the
        command chatters between its extremes. Kept to show exactly that.
        """
        return cls(c=20.0, K=40.0, Phi=0.002)

    @classmethod
    def tuned(cls) -> SlidingGains:
        """C 20, K 40 as in the paper, with ``Phi = 0.4 m/s`` so ``K T / Phi = 1``.

        A boundary layer makes the sampled reaching law a linear contraction
        ``s_{k+1} = (1 - K T / Phi) s_k`` inside it; ``K T / Phi = 1`` is deadbeat,
        the fastest that does not overshoot, and well inside the stable range (0, 2).
        """
        return cls(c=20.0, K=40.0, Phi=0.4)

    def discrete_ratio(self, dt: float) -> float:
        """``K dt / Phi``: inside (0, 2) the sampled reaching law contracts."""
        return self.K * dt / self.Phi


@dataclass(frozen=True)
class SPOGains:
    """Sliding perturbation observer with a third state (Moura, Elmali, Olgac 1997).

    All three poles of the linearised estimation error sit at ``-lambda``:
    ``l1 = k1/eps = 3 lambda``, ``l2 = k2/eps = 3 lambda^2``, ``l3 = k3/eps = lambda^3``.

    The default ``lambda = 20`` was measured on the reference platform at
    10 ms: with the control law's observer-compensation terms the sampled loop
    becomes oscillatory from about ``lambda = 25`` (at 30 the estimate is lost and
    the command chatters), and below about 12 the estimate lags the motion.

    By default (``sampled=True``) the three poles of the *sampled* error map are
    placed at ``z = exp(-lambda T)`` for each leg's own nominal ``a = C_TL / M_TL``
    (:func:`~stewart_pin.control.design.place_poles`, kind ``"spo"``) instead: the
    continuous formulas above ignore ``a`` and, for a valve-controlled leg
    (``a T`` of several units), leave a slow root near ``l3 / (l2 + a l1)``.
    :meth:`paper` is the continuous design (``sampled=False``).

    Attributes:
        lam: Observer pole [1/s].
        eps: Observer boundary layer [m].
        sampled: Place the sampled error map's poles on the real nominal model.
    """

    lam: float = 20.0
    eps: float = 0.002
    sampled: bool = True

    @classmethod
    def paper(cls) -> SPOGains:
        """The classical design, all continuous-time error poles at ``-20`` 1/s."""
        return cls(lam=20.0, sampled=False)

    @classmethod
    def designed(cls, lam: float = 20.0) -> SPOGains:
        """Poles of the sampled error map at ``exp(-lam T)`` on the leg's own nominal model (the default)."""
        return cls(lam=lam, sampled=True)

    def __post_init__(self) -> None:
        """Both finite and > 0."""
        check_positive(self, "lam", "eps")


@dataclass(frozen=True)
class ESOGains:
    """Discrete extended-state observer on the ZOH-exact nominal leg (``smc-eso``).

    The three error poles of the sampled observer (position, velocity and the
    perturbation as a third state) are all placed at ``z = exp(-bandwidth T)``
    exactly, for the leg's own nominal ``a = C_TL / M_TL``
    (:func:`~stewart_pin.control.design.place_poles`). The estimate fed to the
    control law passes a first-order low-pass at ``filter_hz`` (0: none), which
    keeps sensor noise out of the command; the estimate the controller reports is
    the observer's own ``x3``, unfiltered.

    The defaults were measured on the reference platform at 10 ms
    (``benchmarks/study_estimation.py``): on the linear plant the loop chatters
    from about 100 rad/s; on the hydraulic plant (``a T`` about 2.4) estimation
    keeps improving up to 130 rad/s on the paper motion. The margin is narrow off
    the nominal payload: on the paper motion at half amplitude with 350 kg
    (nominal 250 kg) the loop chatters at 130 rad/s, and at 80 rad/s with a
    15 Hz estimate filter, so the filter is off by default.

    The third pole (the perturbation state's) is at ``perturbation_bandwidth`` when
    given (:func:`~stewart_pin.control.eso.error_poles`); by default it is at half the bandwidth on a lightly damped leg (``a T < 1``)
    and at the bandwidth on a strongly damped one (a valve-controlled leg, ``a T`` of
    several units). Measured on the reference platform: on the linear plant (``a T`` =
    0.16) all three poles at 80 rad/s leave the loop near its margin (the roll-pitch cue:
    7 % of the command's energy above 10 Hz and ``psi_nrmse`` 0.54) and turn 10 um RMS of
    leg-length noise into 11 % above 10 Hz; with the third pole at 40 rad/s, 0.2 % and
    0.8 %, for about 45 % more tracking error. On the hydraulic plant (``a T`` = 2.4) the
    same slower pole makes the estimate lag (``psi_nrmse`` 0.13 against 0.09 on the
    paper motion), so it stays with the others there.

    Attributes:
        bandwidth: Continuous-time image of the error poles [rad/s].
        filter_hz: Cut-off of the estimate's low-pass [Hz], 0 for none.
        perturbation_bandwidth: The third pole's image [rad/s], or ``None`` for the rule above.
    """

    bandwidth: float = 80.0
    filter_hz: float = 0.0
    perturbation_bandwidth: float | None = None

    def __post_init__(self) -> None:
        """``bandwidth`` (and ``perturbation_bandwidth`` if given) > 0, ``filter_hz`` >= 0, all finite."""
        check_positive(self, "bandwidth")
        if not (isinstance(self.filter_hz, (int, float)) and math.isfinite(self.filter_hz) and self.filter_hz >= 0):
            raise GainError("ESOGains.filter_hz", self.filter_hz, "a finite number >= 0 [Hz]")
        if self.perturbation_bandwidth is not None:
            check_positive(self, "perturbation_bandwidth")


def check_dt(dt: float) -> float:
    """Control period [s]: finite and > 0."""
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise GainError("dt", dt, "a finite number > 0 [s]")
    return float(dt)
