"""The perturbation a closed-loop run recorded, against one computed independently of the simulator.

``stewart-pin decompose`` runs a scenario in closed loop on the linear plant (Eq. 20, whose
force law :func:`~stewart_pin.model.validation.independent_perturbation` writes out from the
actuator's fields) and compares the recorded ``Psi`` of every sample with the independent one
(``pinocchio.constraintDynamics`` for the accelerations). A sign or scale error in the
plant's force law, its friction, the reduced dynamics or the simulator's bookkeeping of
``Psi`` sets them apart; round-off alone leaves them within 1e-15 of each other.
"""

from __future__ import annotations

import numpy as np

from stewart_pin import HydraulicActuator, NominalModel, StewartPlatform
from stewart_pin.errors import InputError
from stewart_pin.model.validation import IdentityCheck, check_identities, independent_perturbation, perturbation_budget
from stewart_pin.simulation.results import SimulationResult

from .runs import Setup, build, run
from .scenario import Scenario

__all__ = ["RECORDED_TOLERANCE", "closed_loop_check", "identity_report"]

#: Relative tolerance of the recorded ``Psi`` against the independent one: two solves of the same
#: closed-chain dynamics by different factorisations agree to round-off (5e-15 measured on the
#: reference rig); 1e-9 leaves room for an ill-conditioned rig and is far below any modelling error.
RECORDED_TOLERANCE = 1e-9


def closed_loop_check(
    scenario: Scenario, controller: str = "smc-fan", setup: Setup | None = None
) -> tuple[IdentityCheck, SimulationResult]:
    """Run ``controller`` on ``scenario`` (linear plant) and compare its recorded ``Psi`` with the independent one.

    Returns the check (worst relative difference over the samples, as an
    :class:`~stewart_pin.model.validation.IdentityCheck` of kind ``"evidence"``) and the run.

    Raises:
        InputError: A scenario on another plant, with a ``[disturbance]`` or a ``[payload_step]``
            (the independent computation knows the linear plant's force law and one platform).
    """
    if scenario.plant != "linear":
        raise InputError(
            "scenario.plant", f"the closed-loop check runs on the linear plant (Eq. 20), got {scenario.plant!r}"
        )
    for key in ("disturbance", "payload_step"):
        if getattr(scenario, key) is not None:
            raise InputError(f"scenario.{key}", "the closed-loop check runs a scenario without it")
    setup = setup if setup is not None else build(scenario)
    res = run(scenario, controller, setup=setup)
    if res.psi is None or len(res) == 0:
        raise InputError("controller", f"{controller}'s run recorded no perturbation")
    psi = independent_perturbation(setup.platform, setup.actuator, setup.nominal, res.q, res.qd, res.u_applied)
    worst = float(np.max(np.abs(psi - res.psi)) / max(float(np.max(np.abs(res.psi))), 1e-300))
    name = "recorded Psi of a closed loop = constraintDynamics + Eq. 20"
    reason = f"round-off; {controller} on {scenario.name!r}, {len(res)} samples"
    return IdentityCheck(name, worst, RECORDED_TOLERANCE, reason, "evidence"), res


def identity_report(
    platform: StewartPlatform, scenario: Scenario, controller: str = "smc-fan", samples: int = 50, seed: int = 0
) -> tuple[list[IdentityCheck], dict[str, float], NominalModel]:
    """What ``stewart-pin decompose`` reports: the identities, the perturbation's parts and the nominal model they use.

    The identities (:func:`~stewart_pin.model.validation.check_identities`) over ``samples``
    random workspace states drawn with ``seed``, then :func:`closed_loop_check` of ``controller``
    on ``scenario`` (on the linear plant); the parts of ``Psi`` over the standard motion
    (:func:`~stewart_pin.model.validation.perturbation_budget`); both against the analytic nominal
    model of the default actuator at the platform's home pose.
    """
    act = HydraulicActuator()
    home = act.total_dynamics(platform.cylinder_space_dynamics(platform.home_pose, np.zeros(6)))
    nominal = NominalModel.analytic(home, act)
    checks = check_identities(platform, act, nominal, n=samples, seed=seed)
    loop, _ = closed_loop_check(scenario.replace(plant="linear"), controller)
    checks.append(loop)
    return checks, perturbation_budget(platform, act, nominal), nominal
