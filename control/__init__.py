"""Observers, fuzzy adaptive network and sliding mode controllers (numpy only).

Installed and imported as ``stewart_pin.control``; never as a top-level
``control`` package, a name that belongs to python-control.
"""

if __name__ != "stewart_pin.control":  # pragma: no cover - guard against a wrong install
    raise ImportError(
        f"this package must be imported as 'stewart_pin.control', not {__name__!r}; "
        "the top-level name 'control' belongs to python-control"
    )
