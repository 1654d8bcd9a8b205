"""Fuzzy adaptive network of Eq. 6-11 (the paper's 2-6-9-9-1 network), one per leg, vectorised.

Layer 1: two inputs per leg (estimated position and velocity, normalised to
[-1, 1]), each with ``n`` bell membership functions (Jang's bell)

.. math:: \\mu(z) = 1 / (1 + |(z - c)/a|^{2 b})

(centres -1, 0, 1, ``a = 0.5``, ``b = 3.278``; it gives 0.5 halfway between
centres). Layer 2: product inference over all ``n^2`` rules (Eq. 7). Layer 3:
normalisation (Eq. 8). Layers 4-5: singleton output ``theta^T phibar`` (Eq. 9).

The adaptive law (Eq. 11, with the observer errors the print means)

.. math:: \\dot\\theta = -\\gamma (w_1 \\tilde x_1 + w_2 \\tilde x_2)\\, \\bar\\phi - \\sigma \\theta

with ``x~2`` measurable as ``L1 x~1`` inside the observer's boundary layer, or the
true ``x~2`` given from outside (the "oracle" form, for studies). A leakage
``sigma`` and a projection ``|theta| <= theta_max`` keep the weights bounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import GainError
from .model import LegLimits, check_positive, clip

__all__ = ["DEFAULT_ADAPTATION_TIME", "FANConfig", "FuzzyAdaptiveNetwork", "bell", "centre_basis_square"]

#: Adaptation time constant of the default (designed) learning rate [s]: five samples at 10 ms.
DEFAULT_ADAPTATION_TIME = 0.05


def bell(z: np.ndarray, centre: float | np.ndarray, a: float, b: float) -> np.ndarray:
    """Jang's generalised bell ``1 / (1 + |(z - c)/a|^(2b))`` (Eq. 6 as printed), broadcasting ``z`` and ``centre``.

    The print's form gives 0.10 halfway between centres; this one gives 0.5
    (``docs/physics.md``, "Controller equations as corrected", erratum 7).
    """
    return 1.0 / (1.0 + np.abs(z * (1.0 / a) - centre * (1.0 / a)) ** (2.0 * b))


def centre_basis_square(config: FANConfig) -> float:
    """``|phibar|^2`` at the centre of the input square (both normalised inputs 0), Eq. 6-8.

    The operating point at which :func:`~stewart_pin.control.design.fan_learning_rate`
    designs the learning rate.
    """
    mu = bell(np.zeros(1), np.asarray(config.centres, dtype=float), config.width, config.slope)
    phi = np.outer(mu, mu).ravel()
    phibar = phi / phi.sum()
    return float(phibar @ phibar)


@dataclass(frozen=True)
class FANConfig:
    """Structure, input scaling and adaptation of the fuzzy adaptive network.

    Attributes:
        centres: Membership centres on the normalised inputs (default -1, 0, 1).
        width: Bell half-width ``a`` (default 0.5).
        slope: Bell exponent ``b`` (default 3.278, the paper's).
        gamma: Learning constant (paper: 0.95), or ``None`` (the default) to design it per leg for
            ``adaptation_time``. Give one of the two, not both.
        w1: Weight of the position error (paper: 20) [1/m].
        w2: Weight of the velocity error (paper: 100) [s/m].
        position_centre: Leg length mapped to 0 [m]; ``None``: the rig's mid-stroke (:class:`LegLimits`).
        position_scale: Leg-length half-range mapped to +-1 [m]; ``None``: the rig's half stroke.
        velocity_scale: Leg velocity mapped to +-1 [m/s]: the reference rig's scale on every rig (a
            scale that follows the rig's stroke is studied in ``docs/your-rig.md``, "The network's
            inputs", and is not the default).
        leakage: ``sigma`` [1/s], >= 0.
        theta_max: Projection bound on each weight [m/s^2] (in the acceleration form).
        velocity_error: ``"measurable"`` (``x~2 = L1 x~1``) or ``"oracle"`` (given).
        adaptation_time: Time constant [s] for which each leg's learning rate is designed on the
            leg's own nominal model, so that the estimate follows a perturbation as a first-order
            lag with it (:func:`~stewart_pin.control.design.fan_learning_rate`); ``None`` with
            ``gamma`` ``None`` means :data:`DEFAULT_ADAPTATION_TIME`.

    The default is the designed rate; :meth:`paper` gives the printed ``gamma``.
    """

    centres: tuple[float, ...] = (-1.0, 0.0, 1.0)
    width: float = 0.5
    slope: float = 3.278
    gamma: float | None = None
    w1: float = 20.0
    w2: float = 100.0
    position_centre: float | None = None
    position_scale: float | None = None
    velocity_scale: float = 0.3
    leakage: float = 0.0
    theta_max: float = 50.0
    velocity_error: str = "measurable"
    adaptation_time: float | None = None

    def __post_init__(self) -> None:
        """Validate every field."""
        check_positive(
            self,
            "width",
            "slope",
            "w1",
            "w2",
            "velocity_scale",
            "leakage",
            "theta_max",
            allow_zero=("w1", "w2", "leakage"),
        )
        if len(self.centres) < 2 or not all(np.isfinite(self.centres)) or list(self.centres) != sorted(self.centres):
            raise GainError("FANConfig.centres", self.centres, "two or more finite, increasing numbers")
        if self.position_centre is not None and not (
            isinstance(self.position_centre, (int, float)) and np.isfinite(self.position_centre)
        ):
            raise GainError("FANConfig.position_centre", self.position_centre, "a finite number [m] or None")
        if self.position_scale is not None and not (
            isinstance(self.position_scale, (int, float))
            and np.isfinite(self.position_scale)
            and self.position_scale > 0
        ):
            raise GainError("FANConfig.position_scale", self.position_scale, "a finite number > 0 [m] or None")
        if self.gamma is not None:
            check_positive(self, "gamma")
            if self.adaptation_time is not None:
                raise GainError(
                    "FANConfig.adaptation_time",
                    self.adaptation_time,
                    "None when gamma is given (give a learning rate or a time constant, not both)",
                )
        if self.adaptation_time is not None and not (
            isinstance(self.adaptation_time, (int, float))
            and np.isfinite(self.adaptation_time)
            and self.adaptation_time > 0
        ):
            raise GainError("FANConfig.adaptation_time", self.adaptation_time, "a finite number > 0 [s] or None")
        if self.velocity_error not in ("measurable", "oracle"):
            raise GainError("FANConfig.velocity_error", self.velocity_error, "'measurable' or 'oracle'")

    @classmethod
    def paper(cls) -> FANConfig:
        """The paper's network: 3 bells per input, 9 rules, gamma 0.95, w1 20, w2 100."""
        return cls(gamma=0.95)

    @classmethod
    def designed(cls, adaptation_time: float = DEFAULT_ADAPTATION_TIME) -> FANConfig:
        """The paper's network with each leg's learning rate designed for ``adaptation_time`` [s].

        The paper's ``gamma = 0.95`` gives a time constant that scales with the nominal
        ``a = C_TL / M_TL`` (``tau = (L2 + a L1) / (gamma (w1 + w2 L1) |phi|^2)``): 0.40 s on the
        reference platform's linear plant (``a`` = 16 1/s) and 2.9 s on its hydraulic plant
        (``a`` = 236 1/s, the identified pole capped at the slowest oil column). The default
        0.05 s (five samples at 10 ms) gives ``gamma`` = 7.6 and 55 there; of 0.4, 0.2, 0.1 and
        0.05 s it estimated and tracked best on both plants (``benchmarks/study_estimation.py``).
        ``FANConfig()`` is ``designed()``.
        """
        return cls(adaptation_time=adaptation_time)

    @property
    def time_constant(self) -> float | None:
        """The adaptation time constant the rate is designed for [s], ``None`` when ``gamma`` is given."""
        if self.gamma is not None:
            return None
        return DEFAULT_ADAPTATION_TIME if self.adaptation_time is None else self.adaptation_time

    @property
    def rules(self) -> int:
        """Number of rules, ``len(centres)^2``."""
        return len(self.centres) ** 2


class FuzzyAdaptiveNetwork:
    """Six independent networks (one per leg) with on-line adaptation.

    Args:
        config: Structure and adaptation.
        legs: Number of legs (6).
        limits: The rig's stroke, for the input scaling the config leaves to it (``None`` fields).
        gamma: Learning rate per leg; ``None``: the config's ``gamma``. A config that designs its
            rate (``gamma`` ``None``) needs the nominal model, which
            :class:`~stewart_pin.control.estimator.PerturbationEstimator` has and passes here.

    Raises:
        GainError: The config leaves the scaling to the rig and no ``limits`` are given; from
            :meth:`adapt`, when no learning rate is known.
    """

    def __init__(
        self,
        config: FANConfig | None = None,
        legs: int = 6,
        limits: LegLimits | None = None,
        gamma: np.ndarray | float | None = None,
    ) -> None:
        """Weights start at zero."""
        self.config = config if config is not None else FANConfig()
        self.legs = legs
        self.theta = np.zeros((legs, self.config.rules))
        self._c = np.asarray(self.config.centres, dtype=float)
        cfg = self.config
        centre = cfg.position_centre if cfg.position_centre is not None else getattr(limits, "stroke_centre", None)
        scale = cfg.position_scale if cfg.position_scale is not None else getattr(limits, "stroke_half", None)
        if centre is None or scale is None:
            raise GainError("FANConfig.position_centre", cfg.position_centre, "give it, or the rig's LegLimits")
        self._offset = np.array([float(centre), 0.0])
        #: What the inputs are normalised by: the leg length mapped to 0 [m], the length and the velocity
        #: mapped to +-1 [m] and [m/s] (Eq. 23-24's inputs in ``[-1, 1]``).
        self.input_scales = (float(centre), float(scale), float(cfg.velocity_scale))
        self._inv_scale = np.array([1.0 / float(scale), 1.0 / cfg.velocity_scale])
        rate = cfg.gamma if gamma is None else gamma
        #: Learning rate per leg (Eq. 11's ``gamma``); ``None`` until known (a designed config on its own).
        self.gamma: np.ndarray | None = (
            None if rate is None else np.broadcast_to(np.asarray(rate, dtype=float), (legs,)).copy()
        )

    def reset(self, rows: int | None = None) -> None:
        """Weights back to zero: shape (legs, n^2), or (rows, legs, n^2) for ``rows`` runs at once."""
        shape = (self.legs, self.config.rules) if rows is None else (rows, self.legs, self.config.rules)
        if self.theta.shape == shape:
            self.theta[:] = 0.0
        else:
            self.theta = np.zeros(shape)

    def normalise(self, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Inputs scaled to [-1, 1] and clipped, shape (legs, 2) (or (rows, legs, 2) for (rows, legs) inputs)."""
        z = np.empty(np.shape(position) + (2,))
        z[..., 0] = position
        z[..., 1] = velocity
        z = (z - self._offset) * self._inv_scale
        return clip(z, -1.0, 1.0, out=z)

    def memberships(self, z: np.ndarray) -> np.ndarray:
        """Layer 1: ``mu[leg, input, set]``, shape (legs, 2, n)."""
        cfg = self.config
        return bell(z[..., None], self._c, cfg.width, cfg.slope)

    def basis(self, z: np.ndarray) -> np.ndarray:
        """Layers 2-3: normalised firing strengths ``phibar``, shape (legs, n^2) (Eq. 7-8)."""
        mu = self.memberships(z)
        phi = (mu[..., 0, :, None] * mu[..., 1, None, :]).reshape(mu.shape[:-2] + (-1,))
        return phi / phi.sum(axis=-1, keepdims=True)

    def output(self, phibar: np.ndarray) -> np.ndarray:
        """Layers 4-5: ``theta^T phibar`` per leg, shape (legs,) (Eq. 9)."""
        return np.einsum("...r,...r->...", self.theta, phibar)

    def shift(self, phibar: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """Move the output at ``phibar`` by ``delta`` per leg (a normalised gradient step), with projection.

        ``theta += delta phibar / |phibar|^2`` changes ``theta^T phibar`` by exactly ``delta``
        unless the projection ``|theta| <= theta_max`` cuts it.

        Returns:
            The change of the output at ``phibar`` actually made, shape (legs,).
        """
        before = self.output(phibar)
        th = self.theta
        th += (delta / np.einsum("...r,...r->...", phibar, phibar))[..., None] * phibar
        clip(th, -self.config.theta_max, self.config.theta_max, out=th)
        return self.output(phibar) - before

    def adapt(self, phibar: np.ndarray, x1_err: np.ndarray, x2_err: np.ndarray, dt: float) -> None:
        """One Euler step of Eq. 11 with leakage and projection.

        Args:
            phibar: Basis at the current inputs, shape (legs, n^2).
            x1_err: Position estimation errors ``x~1 = x1^ - x1`` [m], shape (legs,).
            x2_err: Velocity estimation errors [m/s], shape (legs,).
            dt: Step [s].
        """
        cfg = self.config
        if self.gamma is None:
            raise GainError(
                "FuzzyAdaptiveNetwork.gamma",
                None,
                "a learning rate: the config designs it on a nominal model (use a PerturbationEstimator, "
                "or give FANConfig(gamma=...) or gamma=...)",
            )
        drive = (-dt * self.gamma) * (cfg.w1 * x1_err + cfg.w2 * x2_err)
        th = self.theta
        if cfg.leakage:
            th *= 1.0 - dt * cfg.leakage
        th += drive[..., None] * phibar
        clip(th, -cfg.theta_max, cfg.theta_max, out=th)
