"""The result of a simulation run: time series, saved to ``.npz`` and exported to CSV."""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path

__all__ = ["SimulationResult"]

_SERIES = ("t", "q", "qd", "l", "ld", "l_measured", "q_ref", "l_ref", "ld_ref", "ldd_ref", "u", "u_applied")


@dataclass(eq=False)
class SimulationResult:
    """Time series of one run, one row per control sample ``t_k = k T``.

    Row ``k`` holds the state at ``t_k`` and the command ``u_k`` the controller
    returned there (held over ``[t_k, t_k+1)``).

    Attributes:
        t: Sample times [s], shape (n,).
        q, qd: Pose [m, rad] and its rate, shape (n, 6).
        l, ld: True leg lengths [m] and velocities [m/s], shape (n, 6).
        l_measured: What the sensors returned [m], shape (n, 6).
        q_ref: Reference pose, shape (n, 6).
        l_ref, ld_ref, ldd_ref: Leg reference, shape (n, 6).
        u: Controller command [V], shape (n, 6).
        u_applied: Command after the valve's saturation [V], shape (n, 6).
        psi: True perturbation of Eq. 22 [N] (``None`` without a nominal model), shape (n, 6).
        internals: What the controller reported (name -> array with n rows).
        meta: Run settings and status (plant, controller, integrator, dt, seed, status, message).
        final_state: Plant state at the end of the last interval.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    l: np.ndarray
    ld: np.ndarray
    l_measured: np.ndarray
    q_ref: np.ndarray
    l_ref: np.ndarray
    ld_ref: np.ndarray
    ldd_ref: np.ndarray
    u: np.ndarray
    u_applied: np.ndarray
    psi: np.ndarray | None = None
    internals: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    final_state: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def completed(self) -> bool:
        """Whether the run reached its end."""
        return self.meta.get("status") == "completed"

    @property
    def leg_error(self) -> np.ndarray:
        """Tracking error ``e = l - l_d`` [m], shape (n, 6)."""
        return self.l - self.l_ref

    # ------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write every series, the internals and the metadata to one ``.npz`` (atomically)."""
        dest = Path(path)
        arrays: dict[str, np.ndarray] = {name: getattr(self, name) for name in _SERIES}
        if self.psi is not None:
            arrays["psi"] = self.psi
        if self.final_state is not None:
            arrays["final_state"] = self.final_state
        for name, arr in self.internals.items():
            arrays[f"internal__{name}"] = arr
        arrays["meta_json"] = np.array(json.dumps(self.meta, sort_keys=True))
        with atomic_path(dest, suffix=".npz") as tmp:
            np.savez(tmp, **arrays)  # type: ignore[arg-type]
        return dest

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as z:
            kw: dict[str, Any] = {name: z[name] for name in _SERIES}
            kw["psi"] = z["psi"] if "psi" in z.files else None
            kw["final_state"] = z["final_state"] if "final_state" in z.files else None
            kw["internals"] = {k[len("internal__") :]: z[k] for k in z.files if k.startswith("internal__")}
            kw["meta"] = json.loads(str(z["meta_json"]))
        return cls(**kw)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """One row per sample; columns ``t``, then ``<series>_<leg or axis>`` for every series."""
        dest = Path(path)
        cols: list[tuple[str, np.ndarray]] = [("t", self.t[:, None])]
        names = [n for n in _SERIES if n != "t"] + (["psi"] if self.psi is not None else [])
        for n in names:
            cols.append((n, getattr(self, n)))
        for n, arr in self.internals.items():
            cols.append((n, arr.reshape(arr.shape[0], -1)))
        header: list[str] = []
        for n, arr in cols:
            header += [n] if arr.shape[1] == 1 and n == "t" else [f"{n}_{i + 1}" for i in range(arr.shape[1])]
        data = np.hstack([a for _, a in cols])
        with open(dest, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(data.tolist())
        return dest
