"""Sliding mode controllers: with the FAN perturbation estimator (the paper's), conventional, with an SPO, an ESO, and the FAN on the ESO.

All act per leg on the nominal model ``xdd = -a xd + b u + Psi_a`` (Eq. 22 in
state form) and satisfy the simulator's controller interface structurally:
``reset(t, lengths)``, ``step(t, lengths, reference) -> u`` [V], ``report()``. Each also has a
batched form, the same code stepping N runs on (N, 6) arrays (:mod:`.batching`).

SMC with perturbation estimator (Eq. 14-17, corrected; ``docs/physics.md``, "Controller equations as corrected"):
with ``e^ = x1^ - x1d`` and ``s^ = e^' + c e^`` (``e^'`` the observer's own
derivative), asking ``s^' = -K sat(s^/Phi)`` gives

.. math::
    u = \\frac{1}{b}\\Big[-f(\\hat x) - \\hat\\Psi_a - K\\,\\mathrm{sat}(\\hat s/\\Phi)
        + L_1 \\tilde x_2 + (L_2 + c L_1 - L_1^2)\\,\\tilde x_1 + \\ddot x_{1d}
        - c(\\hat x_2 - \\dot x_{1d})\\Big] \\qquad (17c)

and with the measurable ``x~2 = L1 x~1`` (17m) the ``x~1`` coefficient becomes
``L2 + c L1``. The print's ``-(k1/eps) x~2`` is ``+``, and ``a1``, ``a2`` belong in
``L1``, ``L2``.

Conventional SMC (Eq. 25) is given the same nominal model for a fair
comparison: ``u = (1/b)[-f(x) - K sat(s/Phi) - c e' + x1d'']`` with ``x2`` the
backward difference of the measurements.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from .batching import Batchable, check_finite, row_failures
from .errors import CallOrderError, ControllerStateError, GainError
from .eso import ExtendedStateObserver
from .estimator import PerturbationEstimator
from .fuzzy import FANConfig, FuzzyAdaptiveNetwork
from .gains import ESOGains, ObserverGains, SlidingGains, SPOGains, check_dt
from .model import LegLimits, LegReferenceLike, NominalLegModel, clip, sat, state_form, vector6
from .observer import SlidingPerturbationObserver
from .synthesis import design_in_modes, designed, reaching_gains


def _sliding_repr(ctrl: Any) -> str:
    """One line of a sliding controller: its class, period and sliding gains (not the arrays it holds)."""
    g = ctrl.sliding
    return f"{type(ctrl).__name__}(T = {ctrl.dt:g} s, c = {g.c:.4g} 1/s, K = {g.K:.4g} m/s^2, Phi = {g.Phi:.4g} m/s)"


__all__ = [
    "SMCWithFAN",
    "ConventionalSMC",
    "PrintedSMC",
    "SMCWithSPO",
    "SMCWithESO",
    "SMCWithESOFAN",
    "sliding_command",
]


def sliding_command(
    form_a: np.ndarray,
    inv_b: np.ndarray,
    sliding: SlidingGains,
    x1_hat: np.ndarray,
    x2_hat: np.ndarray,
    x1_rate: np.ndarray,
    compensation: np.ndarray | float,
    psi_a: np.ndarray,
    ref: tuple[np.ndarray, np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """The corrected Eq. 17 on estimates: the command [V] before clipping, and ``s^`` [m/s].

    .. math::
        \\hat s = \\dot{\\hat x}_1 - \\dot x_{1d} + c(\\hat x_1 - x_{1d}), \\quad
        u = \frac{1}{b}\big[a \\hat x_2 - \\hat\\Psi_a - K\\,\\mathrm{sat}(\\hat s/\\Phi)
            + \\kappa + \\ddot x_{1d} - c(\\hat x_2 - \\dot x_{1d})\big]

    with ``-f(x^) = a x2^`` and ``kappa`` the observer-error compensation:
    ``(L2 + c L1) x~1`` for 17m, ``L1 x~2 + (L2 + c L1 - L1^2) x~1`` for 17c
    (``docs/physics.md``, "Controller equations as corrected").

    Args:
        form_a: Nominal ``a = C_TL / M_TL`` [1/s], shape (6,).
        inv_b: ``1 / b = M_TL / K_sv`` [V s^2/m], shape (6,).
        sliding: Surface slope ``c``, reaching gain ``K`` and boundary layer ``Phi``.
        x1_hat: Position estimate [m].
        x2_hat: Velocity estimate [m/s].
        x1_rate: The observer's own ``d x1^/dt`` [m/s].
        compensation: ``kappa`` [m/s^2].
        psi_a: Perturbation estimate in acceleration form [m/s^2].
        ref: ``(x1d, x1d', x1d'')`` [m, m/s, m/s^2].

    """
    l_d, ld_d, ldd_d = ref
    c = sliding.c
    s_hat = x1_rate - ld_d + c * (x1_hat - l_d)
    v = (form_a - c) * x2_hat + c * ld_d - psi_a - sliding.K * sat(s_hat * (1.0 / sliding.Phi)) + compensation + ldd_d
    return v * inv_b, s_hat


def _limits(limits: Any, owner: str) -> LegLimits:
    """The rig's limits, checked: a controller never assumes a machine's valve or stroke."""
    if not isinstance(limits, LegLimits):
        raise GainError(f"{owner}.limits", limits, "the rig's LegLimits(u_max, stroke_centre, stroke_half)")
    return limits


def _reference(
    ref: LegReferenceLike, check: bool = True, rows: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(l, ld, ldd)`` of the reference, each (6,) (or (rows, 6) for a batched form, checked for shape only)."""
    check = check and rows is None
    return (
        vector6(ref.l, "reference.l", check, rows),
        vector6(ref.ld, "reference.ld", check, rows),
        vector6(ref.ldd, "reference.ldd", check, rows),
    )


def _diagnose(t: float, lengths: np.ndarray, ref: LegReferenceLike, **state: np.ndarray) -> None:
    """Called when the command is not finite: name the bad input, else the bad state."""
    vector6(lengths, "lengths")
    _reference(ref)
    check_finite(t, **state)
    raise ControllerStateError(t, "u")


class SMCWithFAN(Batchable):
    """The paper's controller: SMC with the observer-based FAN perturbation estimator (``smc-fan``).

    Args:
        nominal: Any object with ``M_TL``, ``C_TL``, ``K_sv`` (six values each).
        dt: Control period [s].
        observer: Observer gains (default: the paper's).
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        fan: Network (default :class:`FANConfig`: the paper's network with each leg's learning rate
            designed on its nominal model; :meth:`FANConfig.paper` for the printed ``gamma``).
        law: ``"17m"`` (measurable ``x~2 = L1 x~1``) or ``"17c"`` (uses the
            estimator's ``x~2``, the same unless the FAN runs in oracle mode).
        limits: The rig's valve limit ``u_max`` [V] (the observer is driven by the clipped
            command) and stroke (the FAN's input scaling).
        network: ``False`` switches the network off (``Psi_a^ = 0``; the observer and the law
            stay): the ablation ``smc-fan-no-network``.
        velocity: ``"observer"`` (Eq. 17: the surface and the law on the observer's estimates)
            or ``"differenced"``: the law of Eq. 25 on the measurement, its velocity the backward
            difference, with the network's ``Psi_a^`` subtracted (no observer-error
            compensation): the ablation ``smc-fan-differenced``.
    """

    def __repr__(self) -> str:
        """One line: class, period and sliding gains."""
        return _sliding_repr(self)

    def __init__(
        self,
        nominal: NominalLegModel,
        dt: float = 0.01,
        observer: ObserverGains | None = None,
        sliding: SlidingGains | None = None,
        fan: FANConfig | None = None,
        law: str = "17m",
        *,
        limits: LegLimits,
        network: bool = True,
        velocity: str = "observer",
    ) -> None:
        """Validate and build the estimator."""
        self.form = state_form(nominal)
        self.dt = check_dt(dt)
        self.obs_gains = observer if observer is not None else ObserverGains.paper()
        if law not in ("17m", "17c"):
            raise GainError("SMCWithFAN.law", law, "'17m' or '17c'")
        if velocity not in ("observer", "differenced"):
            raise GainError("SMCWithFAN.velocity", velocity, "'observer' or 'differenced'")
        if not isinstance(network, bool):
            raise GainError("SMCWithFAN.network", network, "True or False")
        self.law = law
        self.network_on = network
        self.velocity = velocity
        self.limits = _limits(limits, "SMCWithFAN")
        self.sliding = (
            sliding
            if sliding is not None
            else reaching_gains(
                SMCWithFAN,
                nominal,
                self.form,
                self.dt,
                self.limits,
                observer=self.obs_gains,
                fan=fan,
                law=law,
                network=network,
                velocity=velocity,
            )
        )
        self.u_max = self.limits.u_max
        fan_config = fan if fan is not None else FANConfig()
        self.estimator = PerturbationEstimator(
            self.obs_gains, fan_config, self.form, self.dt, self.limits, learning=network
        )
        self._prev: np.ndarray | None = None  # the last measurement, for the differenced velocity
        g, sg = self.obs_gains, self.sliding
        self._L1 = g.L1
        self._g17m = g.L2 + sg.c * g.L1
        self._g17c = g.L2 + sg.c * g.L1 - g.L1 * g.L1
        self._inv_b = 1.0 / self.form.b
        self._report: dict[str, np.ndarray] = {}
        self.x2_true: np.ndarray | None = None  # set from outside for oracle studies

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Observer at the first measurement, weights at zero."""
        y = self._vector(lengths, "lengths")
        self.estimator.reset(y)
        self._prev = y.copy()

    def control_law(
        self, x1_err: np.ndarray, x2_err: np.ndarray, psi_a: np.ndarray, ref: tuple[np.ndarray, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. 17 (corrected): the command [V] and ``s^`` [m/s], before clipping."""
        obs = self.estimator.observer
        x1_rate = self.estimator.x1_rate if self.estimator._innovation is not None else obs.position_rate(x1_err)
        if self.law == "17m":
            comp = self._g17m * x1_err
        else:
            comp = self._L1 * x2_err + self._g17c * x1_err
        return sliding_command(self.form.a, self._inv_b, self.sliding, obs.x1, obs.x2, x1_rate, comp, psi_a, ref)

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V] for the interval starting at ``t``."""
        if self._prev is None:
            raise CallOrderError(
                f"{type(self).__name__}.step() before reset(): the observer starts at the first measurement"
            )
        # inputs are checked for shape here and for finiteness through the command:
        # a NaN anywhere reaches u, and then the culprit is named
        y = self._vector(lengths, "lengths", check_finite=False)
        ref = _reference(reference, False, self.rows)
        est = self.estimator
        obs = est.observer
        psi_a = est.estimate(y)
        x2_err = self._L1 * est.x1_err if self.x2_true is None else obs.x2 - self.x2_true
        if self.velocity == "observer":
            u, s_hat = self.control_law(est.x1_err, x2_err, psi_a, ref)
        else:  # Eq. 25 on the measurement, less the network's estimate
            x2_d = (y - self._prev) * (1.0 / self.dt)
            self._prev = y.copy()
            u, s_hat = sliding_command(self.form.a, self._inv_b, self.sliding, y, x2_d, x2_d, 0.0, psi_a, ref)
        # before clipping, which would hide an inf; a NaN weight reaches u through Psi_a^
        if self.rows is not None:  # a batched form: the rows a single run would stop, with its error
            checks = [("theta", est.network.theta), ("x1_hat", obs.x1), ("x2_hat", obs.x2), ("u", u)]
            self.row_errors = row_failures(t, y, ref, checks, trigger="u")
        elif not math.isfinite(u.sum()):
            _diagnose(t, lengths, reference, theta=est.network.theta, x1_hat=obs.x1, x2_hat=obs.x2)
        u = clip(u, -self.u_max, self.u_max)
        # the arrays below are replaced, never mutated, by the next step: no copies needed
        x1_hat, x2_hat = obs.x1, obs.x2
        est.advance(y, u, self.x2_true)
        # the estimate at t_k is the network's once it has adapted on the errors at t_k (at the same basis)
        self._report = {
            "psi_a_hat": est.adapted_estimate(),
            "x1_hat": x1_hat,
            "x2_hat": x2_hat,
            "x1_err": est.x1_err,
            "x2_err": x2_err,
            "s_hat": s_hat,
        }
        return u

    def report(self) -> dict[str, np.ndarray]:
        """Estimates and errors of the last step (``psi_hat`` in force units [N])."""
        out = dict(self._report)
        if "psi_a_hat" in out:
            out["psi_hat"] = -self.form.M_TL * out["psi_a_hat"]
        return out


class ConventionalSMC(Batchable):
    """Conventional SMC of Eq. 25 with the same nominal model (``smc``).

    Args:
        nominal: Nominal model.
        dt: Control period [s].
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def __repr__(self) -> str:
        """One line: class, period and sliding gains."""
        return _sliding_repr(self)

    def __init__(
        self, nominal: NominalLegModel, dt: float = 0.01, sliding: SlidingGains | None = None, *, limits: LegLimits
    ) -> None:
        """Validate."""
        self.form = state_form(nominal)
        self.dt = check_dt(dt)
        self.limits = _limits(limits, "ConventionalSMC")
        self.sliding = (
            sliding
            if sliding is not None
            else reaching_gains(ConventionalSMC, nominal, self.form, self.dt, self.limits)
        )
        self.u_max = self.limits.u_max
        self._prev: np.ndarray | None = None
        self._report: dict[str, np.ndarray] = {}

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Forget the previous measurement."""
        self._prev = self._vector(lengths, "lengths").copy()

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V]."""
        y = self._vector(lengths, "lengths")
        ref = l_d, ld_d, ldd_d = _reference(reference, rows=self.rows)
        x2 = np.zeros(6) if self._prev is None else (y - self._prev) / self.dt
        self._prev = y.copy()
        sg = self.sliding
        e, ed = y - l_d, x2 - ld_d
        s = ed + sg.c * e
        u = clip(self._law(x2, ed, s, ldd_d), -self.u_max, self.u_max)
        self._check(t, y, ref, u=u)
        self._report = {"s": s, "x2": x2}
        return u

    def _law(self, x2: np.ndarray, ed: np.ndarray, s: np.ndarray, ldd_d: np.ndarray) -> np.ndarray:
        """Eq. 25 with the nominal model: ``(1/b)[a x2 - K sat(s/Phi) - c e' + x1d'']`` [V], before clipping."""
        sg, form = self.sliding, self.form
        return (form.a * x2 - sg.K * sat(s / sg.Phi) - sg.c * ed + ldd_d) / form.b

    def report(self) -> dict[str, np.ndarray]:
        """Sliding variable and velocity estimate of the last step."""
        return self._report


class PrintedSMC(ConventionalSMC):
    """Eq. 25 exactly as printed (``smc-paper-printed``): ``u = -K sat(s/Phi) - c e' + l_d''``, in volts.

    The printed law has neither the nominal model's ``1/b`` nor its ``-f(x) = a x2``
    (:class:`ConventionalSMC` adds both, for a fair comparison): ``K`` acts as volts and the
    reference acceleration [m/s^2] and ``c e'`` [m/s^2] are added to the command [V] as numbers.
    Kept as the paper's record beside the corrected baseline; on a rig whose ``b`` is far
    from 1 m/(s^2 V) its loop is not the one the paper's Fig. 7-8 describe.

    Args:
        nominal: Nominal model (only its size is used: the printed law has no model).
        dt: Control period [s].
        sliding: ``c`` [1/s], ``K`` [V], ``Phi`` [m/s] (default: :meth:`SlidingGains.tuned`, the
            reference tuning, as the paper gives no gains for Eq. 25).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def __init__(
        self, nominal: NominalLegModel, dt: float = 0.01, sliding: SlidingGains | None = None, *, limits: LegLimits
    ) -> None:
        """Validate; the gains are the given ones or the reference tuning, never designed."""
        super().__init__(nominal, dt, sliding if sliding is not None else SlidingGains.tuned(), limits=limits)

    def _law(self, x2: np.ndarray, ed: np.ndarray, s: np.ndarray, ldd_d: np.ndarray) -> np.ndarray:
        """Eq. 25 as printed: ``-K sat(s/Phi) - c e' + x1d''``, in volts as they stand."""
        sg = self.sliding
        return -sg.K * sat(s / sg.Phi) - sg.c * ed + ldd_d


class _ObserverSMC(Batchable, ABC):
    """What the observer-based sliding controllers share: nominal form, period, sliding gains, limit, report.

    Args:
        nominal: Nominal model.
        dt: Control period [s].
        observer: The observer's gains (the subclass's kind; ``None``: its defaults).
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def __repr__(self) -> str:
        """One line: class, period and sliding gains."""
        return _sliding_repr(self)

    def __init__(
        self,
        nominal: NominalLegModel,
        dt: float = 0.01,
        observer: Any = None,
        sliding: SlidingGains | None = None,
        *,
        limits: LegLimits,
    ) -> None:
        """Validate and build the observer."""
        self.form = state_form(nominal)
        self.dt = check_dt(dt)
        self.limits = _limits(limits, type(self).__name__)
        self.u_max = self.limits.u_max
        found = None  # the sliding gains a design search already made for the designed observer
        if observer is None:
            observer, found = self._designed_observer(nominal)
        if sliding is None:
            sliding = (
                found
                if found is not None
                else reaching_gains(
                    type(self), nominal, self.form, self.dt, self.limits, observer=observer, **self._design_options()
                )
            )
        self.sliding = sliding
        self.observer = self._observer(observer)
        self._report: dict[str, np.ndarray] = {}
        self._ready = False

    def _check_ready(self) -> None:
        if not self._ready:
            raise CallOrderError(
                f"{type(self).__name__}.step() before reset(): the observer starts at the first measurement"
            )

    @abstractmethod
    def _observer(self, gains: Any) -> Any:
        """Build the subclass's observer from its gains."""

    @abstractmethod
    def _designed_observer(self, nominal: NominalLegModel) -> tuple[Any, SlidingGains | None]:
        """The observer gains designed for this rig, period and nominal leg, and their sliding gains.

        The sliding gains are those a design search already made for the observer found
        (:func:`~stewart_pin.control.synthesis.design_in_modes`), else ``None``.
        """

    def _design_options(self) -> dict[str, Any]:
        """Options beyond the observer the sampled-loop search builds this controller with."""
        return {}

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Observer at the first measurement."""
        self.observer.reset(self._vector(lengths, "lengths"))
        self._ready = True

    def report(self) -> dict[str, np.ndarray]:
        """Estimates of the last step (``psi_hat`` in force units [N])."""
        return self._report


class SMCWithSPO(_ObserverSMC):
    """SMC with a third-order sliding perturbation observer (``smc-spo``), the classical baseline.

    The control law is that of :class:`SMCWithFAN` (17m) with ``Psi_a^ = x3^``
    and the observer's ``L1 = 3 lambda``, ``L2 = 3 lambda^2``.

    Args:
        nominal: Nominal model.
        dt: Control period [s].
        observer: SPO gains (default :class:`SPOGains`: the sampled error poles placed on the leg's
            nominal model; :meth:`SPOGains.paper` for the classical continuous design).
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def _observer(self, gains: SPOGains) -> SlidingPerturbationObserver:
        return SlidingPerturbationObserver(gains, self.form, self.dt)

    def _designed_observer(self, nominal: NominalLegModel) -> tuple[SPOGains, None]:
        return designed("spo", self.dt, self.limits)["observer"], None

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V]."""
        self._check_ready()
        y = self._vector(lengths, "lengths")
        ref = _reference(reference, rows=self.rows)
        obs, sg, form = self.observer, self.sliding, self.form
        L1, L2, _ = obs.L
        x1_err = obs.x1 - y
        comp = (L2 + sg.c * L1) * x1_err  # 17m
        u, s_hat = sliding_command(
            form.a, 1.0 / form.b, sg, obs.x1, obs.x2, obs.position_rate(x1_err), comp, obs.x3, ref
        )
        u = clip(u, -self.u_max, self.u_max)
        self._check(t, y, ref, u=u, x3_hat=obs.x3)
        obs.advance(y, u)
        # the estimate at t_k is the observer's after it has taken in y_k (its x3 update does not involve u_k)
        self._report = {
            "psi_hat": -form.M_TL * obs.x3,
            "psi_a_hat": obs.x3,
            "x1_err": x1_err,
            "x2_err": L1 * x1_err,
            "s_hat": s_hat,
        }
        return u


class SMCWithESO(_ObserverSMC):
    r"""Sliding mode control on a discrete extended-state observer (``smc-eso``), beyond the paper.

    The surface ``s = e' + c e`` and the reaching law ``-K sat(s/Phi)`` of Eq. 14-17,
    realised exactly on the sampled observer: with the ESO's one-step prediction
    (:class:`~stewart_pin.control.eso.ExtendedStateObserver`, the measurement at
    ``t_k`` included), the command is the one that brings the predicted surface to

    .. math::
        \hat s_{k+1} = \hat s_k - T K\,\mathrm{sat}(\hat s_k / \Phi)

    with the reference advanced by its Taylor expansion over the sample. The
    continuous-time form of Eq. 17 assumes the estimate moves continuously; on a
    predictor sampled at 10 ms it does not, and used unchanged it made this loop
    chatter (measured on the reference platform).

    Args:
        nominal: Nominal model.
        dt: Control period [s].
        observer: ESO bandwidth and estimate filter (default :class:`ESOGains`).
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        limits: The rig's limits (the valve command limit ``u_max`` [V]).
    """

    def _designed_observer(self, nominal: NominalLegModel) -> tuple[ESOGains, SlidingGains]:
        # the largest bandwidth whose loop is stable in every rigid-body mode (synthesis.design_in_modes)
        return design_in_modes(
            type(self), nominal, self.dt, self.limits, lambda w: ESOGains(bandwidth=w), **self._design_options()
        )

    def _observer(self, gains: ESOGains) -> ExtendedStateObserver:
        obs = ExtendedStateObserver(gains, self.form, self.dt)
        self._gain_u = (obs._p + self.sliding.c * obs._g12) * self.form.b  # d s_{k+1} / d u
        return obs

    def _learned(self) -> np.ndarray | float:
        """The part of the perturbation known before the measurement at ``t_k`` [m/s^2]: none here."""
        return 0.0

    def _learn(self, learned: np.ndarray | float) -> None:
        """After the observer's update: nothing to learn here."""

    def step(self, t: float, lengths: np.ndarray, reference: LegReferenceLike) -> np.ndarray:
        """Six valve commands [V]."""
        self._check_ready()
        y = self._vector(lengths, "lengths")
        ref = l_d, ld_d, ldd_d = _reference(reference, rows=self.rows)
        obs, sg, T = self.observer, self.sliding, self.dt
        c = sg.c
        nu = y - obs.x1
        s_hat = obs.x2 - ld_d + c * (obs.x1 - l_d)
        target = s_hat - T * sg.K * sat(s_hat * (1.0 / sg.Phi))
        l_next = l_d + T * ld_d + 0.5 * T * T * ldd_d
        ld_next = ld_d + T * ldd_d
        l1, l2, _ = obs.L
        learned = self._learned()
        psi_a = obs.psi_a + learned
        x1_free = obs.x1 + obs._p * obs.x2 + obs._g12 * psi_a + l1 * nu  # the prediction at u = 0
        x2_free = obs._e * obs.x2 + obs._p * psi_a + l2 * nu
        u = (target - (x2_free - ld_next + c * (x1_free - l_next))) / self._gain_u
        u = clip(u, -self.u_max, self.u_max)
        self._check(t, y, ref, u=u, psi_a_hat=psi_a)
        obs.advance(y, u, learned)
        # the estimate at t_k is the observer's after it has taken in y_k (its x3 update does not involve u_k)
        # (the law uses the low-passed psi_a when ESOGains.filter_hz > 0; the estimate reported is x3 itself)
        estimate = obs.x3 + learned
        self._report = {"psi_hat": -self.form.M_TL * estimate, "psi_a_hat": estimate, "x1_err": -nu, "s_hat": s_hat}
        self._learn(learned)
        return u


class SMCWithESOFAN(SMCWithESO):
    r"""The ESO of ``smc-eso`` with the paper's fuzzy adaptive network stacked on it (``smc-eso-fan``), beyond the paper.

    The network (Eq. 6-10, on the ESO's position and velocity estimates) supplies a
    state-dependent part ``f(x^)`` of the perturbation, which the observer takes as a
    known input held over the sample; the observer's ``x3`` estimates the rest. After
    each update the network takes over a fraction ``T / tau`` of ``x3``:

    .. math::
        \Delta_k = \frac{T}{\tau}\hat x_{3,k}, \quad
        \theta \mathrel{+}= \Delta_k \frac{\bar\phi_k}{|\bar\phi_k|^2}, \quad
        \hat x_{3,k} \mathrel{-}= \Delta_k

    which leaves the total estimate ``f + x3`` at ``t_k`` unchanged (so the observer's
    error dynamics are those of ``smc-eso``) and moves into the network what recurs
    with the state. ``tau`` is the network config's time constant
    (:attr:`FANConfig.time_constant`, a config with a printed ``gamma`` is refused).

    Args:
        nominal: Nominal model.
        dt: Control period [s].
        observer: ESO bandwidth and estimate filter (default :class:`ESOGains`).
        sliding: Surface and reaching law (default: :meth:`SlidingGains.tuned`).
        fan: Network structure, input scaling and the time constant ``tau`` (default: :class:`FANConfig`).
        limits: The rig's limits (valve limit, stroke for the network's input scaling).
    """

    def __init__(
        self,
        nominal: NominalLegModel,
        dt: float = 0.01,
        observer: ESOGains | None = None,
        sliding: SlidingGains | None = None,
        fan: FANConfig | None = None,
        *,
        limits: LegLimits,
    ) -> None:
        """Validate and build the observer and the network."""
        self._fan_option = fan
        super().__init__(nominal, dt, observer, sliding, limits=limits)
        cfg = fan if fan is not None else FANConfig()
        if cfg.time_constant is None:
            raise GainError(
                "SMCWithESOFAN.fan", cfg, "a FANConfig with a time constant (gamma None), not a printed gamma"
            )
        self.network = FuzzyAdaptiveNetwork(cfg, limits=self.limits)  # no Eq. 11 rate: it learns by shift()
        self._share = self.dt / cfg.time_constant
        self._phibar = self.network.basis(self.network.normalise(self.observer.x1, self.observer.x2))

    def _design_options(self) -> dict[str, Any]:
        return {"fan": self._fan_option}

    def reset(self, t: float, lengths: np.ndarray) -> None:
        """Observer at the first measurement, weights at zero."""
        super().reset(t, lengths)
        self.network.reset(self.rows)

    def _learned(self) -> np.ndarray:
        net, obs = self.network, self.observer
        self._phibar = net.basis(net.normalise(obs.x1, obs.x2))
        return net.output(self._phibar)

    def _learn(self, learned: np.ndarray | float) -> None:
        obs = self.observer
        moved = self.network.shift(self._phibar, self._share * obs.x3)
        obs.x3 = obs.x3 - moved
        obs.psi_a = obs.psi_a - moved
