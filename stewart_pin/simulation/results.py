"""The result of a simulation run: time series, saved to ``.npz``, exported to CSV, pandas and xarray.

``to_dataframe()`` and ``to_xarray()`` need the optional extras ``stewart-pin[pandas]`` /
``stewart-pin[xarray]``; both keep every array and the metadata, and
:meth:`SimulationResult.from_dataframe` / :meth:`SimulationResult.from_xarray` read them back.
"""

from __future__ import annotations

import csv
import importlib
import json
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path
from ..display import html_table
from ..errors import InputError, MissingExtraError
from ..files import check_readable

__all__ = ["SimulationResult"]

_SERIES = ("t", "q", "qd", "l", "ld", "l_measured", "q_ref", "l_ref", "ld_ref", "ldd_ref", "u", "u_applied")
#: Series over the pose axes (the others are over the six legs).
_POSE_SERIES = ("q", "qd", "q_ref")
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
LEGS = tuple(range(1, 7))
#: Units of each series, for tables and datasets.
UNITS = {
    "t": "s",
    "q": "m, rad",
    "qd": "m/s, rad/s",
    "q_ref": "m, rad",
    "l": "m",
    "ld": "m/s",
    "l_measured": "m",
    "l_ref": "m",
    "ld_ref": "m/s",
    "ldd_ref": "m/s^2",
    "u": "V",
    "u_applied": "V",
    "psi": "N",
}


def optional_module(module: str, extra: str) -> Any:
    """The optional-extra module ``module``, or :class:`~stewart_pin.errors.MissingExtraError` naming ``extra``."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(module, extra) from exc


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

    def __repr__(self) -> str:
        """One line: controller, plant, samples, time span and status (not the arrays)."""
        m = self.meta
        span = f"{self.t[0]:.3g}-{self.t[-1]:.4g} s" if len(self) else "no samples"
        status = m.get("status", "?") + (f" ({m['message']})" if m.get("message") else "")
        return (
            f"SimulationResult({m.get('controller', '?')} on the {m.get('plant', '?')} plant: "
            f"{len(self)} samples, {span}, {status})"
        )

    def _repr_html_(self) -> str:
        """A notebook's view: the one line, and per leg the RMS and largest error [mm], RMS command [V], final length [m]."""
        e, rows = self.leg_error, []
        for i in range(6):
            if len(self):
                rms = float(np.sqrt(np.mean(e[:, i] ** 2))) * 1e3
                peak = float(np.abs(e[:, i]).max()) * 1e3
                u_rms = float(np.sqrt(np.mean(self.u[:, i] ** 2)))
                rows.append([i + 1, f"{rms:.3f}", f"{peak:.3f}", f"{u_rms:.3f}", f"{self.l[-1, i]:.4f}"])
            else:
                rows.append([i + 1, "-", "-", "-", "-"])
        header = ["leg", "RMS e [mm]", "max |e| [mm]", "RMS u [V]", "final l [m]"]
        return html_table(repr(self), header, rows, ["e = l - l_d over the whole run (no transient removed)"])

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
        """Read a result written by :meth:`save`.

        Raises:
            InputError: Not a regular file of at most ``LIMITS["run"]`` bytes, not an ``.npz`` this
                package wrote (a series missing, metadata that is not JSON), or series whose
                lengths disagree with ``t`` (one line naming what is wrong).
        """
        check_readable(path, "run")
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [n for n in (*_SERIES, "meta_json") if n not in z.files]
                if missing:
                    raise InputError("run", f"{path}: not a run this package wrote (missing {', '.join(missing)})")
                kw: dict[str, Any] = {name: z[name] for name in _SERIES}
                kw["psi"] = z["psi"] if "psi" in z.files else None
                kw["final_state"] = z["final_state"] if "final_state" in z.files else None
                kw["internals"] = {k[len("internal__") :]: z[k] for k in z.files if k.startswith("internal__")}
                meta = json.loads(str(z["meta_json"]))
        except InputError:
            raise
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:  # JSONDecodeError is a ValueError
            raise InputError("run", f"{path}: not a run this package wrote ({type(exc).__name__}: {exc})") from None
        if not isinstance(meta, dict):
            raise InputError("run", f"{path}: its metadata is not a table")
        n = len(kw["t"]) if np.ndim(kw["t"]) == 1 else -1
        for name, arr in (
            [(k, kw[k]) for k in _SERIES if k != "t"] + [("psi", kw["psi"])] + list(kw["internals"].items())
        ):
            if arr is not None and (np.ndim(arr) < 1 or len(arr) != n):
                raise InputError(
                    "run", f"{path}: series {name!r} has {len(arr) if np.ndim(arr) else 0} rows, t has {n}"
                )
        kw["meta"] = meta
        return cls(**kw)

    # ------------------------------------------------------------ pandas / xarray
    def _named_series(self) -> list[tuple[str, np.ndarray]]:
        out = [(n, getattr(self, n)) for n in _SERIES if n != "t"]
        if self.psi is not None:
            out.append(("psi", self.psi))
        return out

    def to_dataframe(self) -> Any:
        """A pandas ``DataFrame``: index ``t`` [s], columns ``(series, axis or leg)``; metadata in ``attrs``.

        Internals appear as ``("internal:<name>", k)`` columns (flattened per row; their shapes
        in ``attrs["internal_shapes"]``). Needs the ``pandas`` extra.
        """
        pd = optional_module("pandas", "pandas")
        blocks, keys = [], []
        for name, arr in self._named_series():
            comps = AXES if name in _POSE_SERIES else LEGS
            blocks.append(np.asarray(arr, dtype=float))
            keys += [(name, str(c)) for c in comps]
        shapes = {}
        for name, arr in self.internals.items():
            flat = np.asarray(arr, dtype=float).reshape(arr.shape[0], -1)
            shapes[name] = list(arr.shape[1:])
            blocks.append(flat)
            keys += [(f"internal:{name}", str(k)) for k in range(flat.shape[1])]
        data = np.hstack(blocks) if blocks else np.empty((len(self), 0))
        cols = pd.MultiIndex.from_tuples(keys, names=["series", "component"])
        df = pd.DataFrame(data, index=pd.Index(self.t, name="t"), columns=cols)
        df.attrs["meta"] = json.loads(json.dumps(self.meta))
        df.attrs["units"] = dict(UNITS)
        df.attrs["internal_shapes"] = shapes
        if self.final_state is not None:
            df.attrs["final_state"] = np.asarray(self.final_state).tolist()
        return df

    @classmethod
    def from_dataframe(cls, df: Any) -> SimulationResult:
        """The result :meth:`to_dataframe` wrote (every array and the metadata)."""
        kw: dict[str, Any] = {"t": np.asarray(df.index, dtype=float)}
        for name in _SERIES[1:] + ("psi",):
            if name in df.columns.get_level_values(0):
                kw[name] = df[name].to_numpy(dtype=float)
        internals = {}
        for name, shape in df.attrs.get("internal_shapes", {}).items():
            internals[name] = df[f"internal:{name}"].to_numpy(dtype=float).reshape((len(df), *shape))
        fs = df.attrs.get("final_state")
        return cls(
            **kw,
            internals=internals,
            meta=dict(df.attrs.get("meta", {})),
            final_state=None if fs is None else np.asarray(fs, dtype=float),
        )

    def to_xarray(self) -> Any:
        """An xarray ``Dataset``: dimensions ``time``, ``axis`` and ``leg`` (a controller's per-leg report too); units per variable; metadata in ``attrs``.

        ``attrs["meta_json"]`` holds the whole metadata (nested values included), and its
        scalar entries are attributes too. Needs the ``xarray`` extra.
        """
        xr = optional_module("xarray", "xarray")
        variables: dict[str, Any] = {}
        for name, arr in self._named_series():
            dim = "axis" if name in _POSE_SERIES else "leg"
            variables[name] = (("time", dim), np.asarray(arr, dtype=float), {"units": UNITS[name]})
        for name, arr in self.internals.items():
            # a controller's per-leg report (n, 6) shares the leg dimension; other shapes get their own
            if arr.ndim == 2 and arr.shape[1] == len(LEGS):
                dims: tuple[str, ...] = ("time", "leg")
            else:
                dims = ("time",) + tuple(f"{name}_dim{i}" for i in range(1, arr.ndim))
            variables[f"internal_{name}"] = (dims, np.asarray(arr, dtype=float))
        if self.final_state is not None:
            variables["final_state"] = (("state",), np.asarray(self.final_state, dtype=float))
        coords = {"time": ("time", self.t, {"units": "s"}), "axis": list(AXES), "leg": list(LEGS)}
        attrs: dict[str, Any] = {"meta_json": json.dumps(self.meta, sort_keys=True)}
        attrs.update(
            {k: v for k, v in self.meta.items() if isinstance(v, (str, int, float)) and not isinstance(v, bool)}
        )
        return xr.Dataset(variables, coords=coords, attrs=attrs)

    @classmethod
    def from_xarray(cls, ds: Any) -> SimulationResult:
        """The result :meth:`to_xarray` wrote (every array and the metadata)."""
        kw: dict[str, Any] = {"t": np.asarray(ds["time"].values, dtype=float)}
        for name in _SERIES[1:] + ("psi",):
            if name in ds:
                kw[name] = np.asarray(ds[name].values, dtype=float)
        internals = {
            k[len("internal_") :]: np.asarray(v.values) for k, v in ds.data_vars.items() if k.startswith("internal_")
        }
        fs = np.asarray(ds["final_state"].values) if "final_state" in ds else None
        return cls(**kw, internals=internals, meta=json.loads(ds.attrs["meta_json"]), final_state=fs)

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """One row per sample; columns ``t``, then ``<series>_<leg or axis>`` for every series.

        The first lines are comments (``# ``) carrying the metadata as JSON and the units, so the
        file says what run it is (``pandas.read_csv(path, comment="#")`` reads the table).
        """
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
        with atomic_path(dest, suffix=".csv") as tmp, open(tmp, "w", newline="") as fh:
            fh.write("# stewart-pin simulation result\n")
            fh.write(f"# meta: {json.dumps(self.meta, sort_keys=True)}\n")
            fh.write(f"# units: {json.dumps(UNITS)}\n")
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(data.tolist())
        return dest
