"""The comparison's report: ``report.md`` beside the files, and one self-contained ``report.html``.

Both say the same things from the same parts: the scenario line, the table
(:func:`~stewart_pin.analysis.compare.table_cells`), what each metric means, the
figures with their captions (the paper's figure numbers where they
correspond) and the scenario as TOML. ``report.html`` is the animation page of
:mod:`stewart_pin.analysis.page` with the report around it: the animated
platforms and their synchronised plot on top, every figure embedded, nothing
fetched from anywhere.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

from .page import Stage, escape, render_page
from .palette import controller_colours
from .scenario import Scenario, scenario_to_toml
from .table import table_cells, table_columns

__all__ = ["CAPTIONS", "markdown_report", "html_report"]

#: Figure key -> caption (the paper's figure numbers where they correspond).
CAPTIONS = {
    "reference": "Reference leg positions and velocities (the paper's Fig. 5-6).",
    "tracking_errors": "Leg position and velocity errors per controller (Fig. 7-10).",
    "error_envelopes": "Worst leg's |e| per controller against time, log scale (colours as in the animation).",
    "estimation_errors": "Observer estimation errors (Fig. 11-12).",
    "perturbation": "Perturbation per leg: interval mean Psi_bar (black), raw samples (grey), estimates (Fig. 13-14).",
    "estimation_spectra": "Spectrum of each estimator's error against Psi_bar: where in frequency it fails.",
    "commands": "Valve commands: chattering shows here.",
}

METRICS_TEXT = (
    "RMS and peak of the leg error `e = l - l_d` (mean over legs; peak over legs), total variation of the "
    "command per second and its energy fraction above 10 Hz (chattering), normalised RMS error of the "
    "perturbation estimate against the exact interval mean `Psi_bar` of Eq. 22 (`Psi NRMSE`; `Psi skill` "
    "with each leg's standard deviation of `Psi_bar` as unit, a constant estimate scoring about 1; `raw NRMSE` "
    "against the raw sample of `Psi`), and the time after which the first error stays below 20 % of "
    "RMS(Psi_bar) (`never`: it does not settle; `-`: no estimator, or no perturbation to estimate)."
)


def _kg(m: float | None) -> str:
    return "the URDF's own" if m is None else f"{m:g} kg"


def scenario_line(s: Scenario, nominal_source: str) -> str:
    """One sentence: rig, duration, period, plant, payloads, nominal model, K_sv error, transient."""
    src = s.rig.source()
    where = f"`{src['file']}` (sha256 {src['sha256'][:12]})" if src["file"] else "a geometry"
    return (
        f"Rig `{s.rig.name}` ({where}; fingerprint {s.rig.fingerprint()[:12]}). "
        f"{s.duration:g} s at a {s.dt * 1e3:g} ms control period on the `{s.plant}` plant; true payload "
        f"{_kg(s.true_payload)}, nominal model for {_kg(s.nominal_payload)} ({nominal_source}); K_sv error "
        f"{s.ksv_error:+.0%}; metrics after the first {s.transient:g} s."
    )


def markdown_report(
    s: Scenario, nominal_source: str, table: str, files: dict[str, str], warnings: tuple[str, ...] = ()
) -> str:
    """``report.md``: the table as text, figures as links to the PNG files, the HTML report linked."""
    lines = [f"# Controller comparison: scenario `{s.name}`", "", scenario_line(s, nominal_source), ""]
    if warnings:
        lines += ["## Sizing: what the rig cannot do on this scenario", ""] + [f"- {w}" for w in warnings] + [""]
    if "report_html" in files:
        lines += [f"[Open the interactive report (animation, plot, figures)]({files['report_html']})", ""]
    lines += ["```", table, "```", "", METRICS_TEXT, ""]
    for key, name in files.items():
        if key in CAPTIONS:
            lines += [f"![{key}]({name})", "", CAPTIONS[key], ""]
    lines += ["## Scenario", "", "```toml", scenario_to_toml(s).rstrip(), "```", ""]
    return "\n".join(lines)


def _html_table(rows: list[list[str]], notes: list[str], colours: dict[str, str]) -> str:

    head = "".join(f"<th>{escape(h)}</th>" for h, _ in table_columns())
    body = []
    for cells in rows:
        name = cells[0].removesuffix(" *")
        swatch = f'<span class="swatch" style="background:{colours.get(name, "#999")}"></span>'
        first = f"<td>{swatch}{escape(cells[0])}</td>"
        body.append("<tr>" + first + "".join(f"<td>{escape(c)}</td>" for c in cells[1:]) + "</tr>")
    foot = "".join(f"<p><small>{escape(n)}</small></p>" for n in notes)
    return f'<table id="sp-table"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>{foot}'


def html_report(
    s: Scenario,
    nominal_source: str,
    metrics_by_name: dict[str, dict[str, Any]],
    figures: dict[str, str],
    folder: Path,
    stage: Stage | None,
    magnification: str,
    warnings: tuple[str, ...] = (),
) -> bytes:
    """``report.html``: the stage (if any), the table, every figure of ``figures`` (read from ``folder``) inline."""
    rows, notes = table_cells(metrics_by_name)
    parts = [
        '<main class="sp-report">',
        f"<h2>Results</h2><p>{escape(scenario_line(s, nominal_source))}</p>",
        *(
            ['<section id="sp-sizing"><h3>Sizing: what the rig cannot do on this scenario</h3><ul>']
            + [f"<li>{escape(w)}</li>" for w in warnings]
            + ["</ul></section>"]
            if warnings
            else []
        ),
        _html_table(rows, notes, controller_colours(metrics_by_name)),
        f"<p><small>{escape(METRICS_TEXT)}</small></p>",
    ]
    for key, name in figures.items():
        if key not in CAPTIONS:
            continue
        data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
        parts.append(
            f'<figure id="fig-{escape(key)}"><img alt="{escape(key)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{escape(CAPTIONS[key])}</figcaption></figure>"
        )
    parts += ["<h2>Scenario</h2>", f"<pre>{escape(scenario_to_toml(s).rstrip())}</pre>", "</main>"]
    subtitle = magnification if stage is not None else "no animation (compare --no-animation)"
    return render_page(f"Controller comparison: scenario {s.name}", subtitle, stage, "\n".join(parts))
