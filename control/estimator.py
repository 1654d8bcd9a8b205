"""Perturbation estimator of Eq. 12: the sliding state observer with a fuzzy adaptive network.

At each sample ``k`` with measurement ``y_k``: the network reads the estimated
state, gives ``Psi_a^ = theta^T phibar(x^)`` (Eq. 10); the controller uses it;
then the observer advances with the applied command and the weights adapt with
the observer errors (Eq. 11).
"""

from __future__ import annotations

import numpy as np

from .design import fan_learning_rate
from .errors import CallOrderError, ControlInputError
from .fuzzy import FANConfig, FuzzyAdaptiveNetwork, centre_basis_square
from .gains import ObserverGains
from .model import LegLimits, StateForm
from .observer import SlidingStateObserver

__all__ = ["PerturbationEstimator"]


class PerturbationEstimator:
    """Observer-based fuzzy adaptive network for six legs (Eq. 12).

    Args:
        observer: Observer gains.
        fan: Network configuration.
        form: Nominal state-form coefficients.
        dt: Sample period [s].
        limits: The rig's limits (the network's input scaling, where ``fan`` leaves it to the rig).
        learning: ``False``: the network is switched off (``Psi_a^ = 0`` throughout, the weights
            never adapt): the observer of Eq. 12 alone, for the ablation of the network.
    """

    def __init__(
        self,
        observer: ObserverGains,
        fan: FANConfig,
        form: StateForm,
        dt: float,
        limits: LegLimits | None = None,
        learning: bool = True,
    ) -> None:
        """Build the observer and the network."""
        self.observer = SlidingStateObserver(observer, form, dt)
        tau = fan.time_constant
        gamma = None
        if tau is not None:  # the default: each leg's rate designed on its own nominal model
            gamma = fan_learning_rate(form.a, observer.L1, observer.L2, fan.w1, fan.w2, centre_basis_square(fan), tau)
        self.network = FuzzyAdaptiveNetwork(fan, limits=limits, gamma=gamma)
        self.form = form
        self.dt = dt
        self._phibar = np.full((6, fan.rules), 1.0 / fan.rules)
        self.psi_a = np.zeros(6)
        self.x1_err = np.zeros(6)
        self.x2_err = np.zeros(6)
        self._innovation: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._L1 = observer.L1
        self.learning = bool(learning)

    def reset(self, lengths: np.ndarray) -> None:
        """Observer at the measured lengths, weights at zero (lengths (rows, 6): ``rows`` runs at once)."""
        self.observer.reset(lengths)
        self.network.reset(None if np.ndim(lengths) == 1 else len(lengths))
        self.psi_a = np.zeros(np.shape(lengths))

    def estimate(self, y: np.ndarray) -> np.ndarray:
        """``Psi_a^`` [m/s^2] at the current estimated state; also sets ``x1_err``."""
        obs = self.observer
        self._innovation = obs.innovation(y)
        self.x1_err = self._innovation[0]
        if not self.learning:  # the network off: nothing estimated, nothing learnt
            self.psi_a = np.zeros(np.shape(y))
            return self.psi_a
        z = self.network.normalise(obs.x1, obs.x2)
        self._phibar = self.network.basis(z)
        self.psi_a = self.network.output(self._phibar)
        return self.psi_a

    def advance(self, y: np.ndarray, u: np.ndarray, x2_true: np.ndarray | None = None) -> None:
        """Advance the observer under the applied ``u`` and adapt the weights.

        Args:
            y: The measurement used in :meth:`estimate` [m].
            u: Applied command [V].
            x2_true: True leg velocities [m/s] for the ``"oracle"`` velocity error;
                ignored in ``"measurable"`` mode (``x~2 = L1 x~1``).
        """
        cfg = self.network.config
        if cfg.velocity_error == "oracle":
            if x2_true is None:
                raise ControlInputError("FANConfig.velocity_error = 'oracle' needs the true velocity x2_true")
            self.x2_err = self.observer.x2 - x2_true
        else:
            self.x2_err = self._L1 * self.x1_err
        if self.learning:
            self.network.adapt(self._phibar, self.x1_err, self.x2_err, self.dt)
        # psi_a is replaced (not mutated) by the next estimate, so callers may keep it
        if self._innovation is None:
            self._innovation = self.observer.innovation(y)
        self.observer.advance_with(*self._innovation, u, self.psi_a)
        self._innovation = None

    def adapted_estimate(self) -> np.ndarray:
        """``Psi_a^`` [m/s^2] at the basis of the last :meth:`estimate`, with the weights :meth:`advance` adapted.

        This is the estimate at ``t_k`` that has taken in the measurement at ``t_k``
        (the control law at ``t_k`` used the one before the adaptation).
        """
        if not self.learning:
            return np.zeros(self.psi_a.shape)
        return self.network.output(self._phibar)

    @property
    def x1_rate(self) -> np.ndarray:
        """The observer's ``x1^'`` at the last :meth:`estimate` [m/s]."""
        if self._innovation is None:
            raise CallOrderError("x1_rate is defined between estimate() and advance()")
        return self._innovation[2]

    @property
    def psi(self) -> np.ndarray:
        """``Psi^`` in force units [N]: ``-M_TL Psi_a^`` (Eq. 22's sign)."""
        return -self.form.M_TL * self.psi_a
