"""Scenarios, runs, metrics, figures, animation export and the ``stewart-pin`` CLI.

Installed and imported as ``stewart_pin.analysis``; it composes the model
(``stewart_pin``) and the controllers (``stewart_pin.control``).
"""

if __name__ != "stewart_pin.analysis":  # pragma: no cover - guard against a wrong install
    raise ImportError(f"this package must be imported as 'stewart_pin.analysis', not {__name__!r}")
