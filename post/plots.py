"""Figures of transient histories and their amplitude spectra.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no global
state, no backend switch), so the figures show in a notebook and save from scripts alike;
:func:`save_figure` writes one as PNG atomically.
"""

from __future__ import annotations

import numpy as np

from hullvib.io_utils import atomic_path

from .spectra import amplitude_spectrum


def new_figure(figsize) -> "Figure":
    """A matplotlib Figure not registered with pyplot."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def save_figure(fig, path: str, dpi: int = 110) -> str:
    """Write ``fig`` as PNG to ``path`` atomically; returns ``path``."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return path


def line_figure(series, xlabel: str, ylabel: str, title: str, xlim=None):
    """A Figure of labelled curves ``series`` = [(label, x, y), ...]."""
    fig = new_figure((8, 4.2))
    ax = fig.subplots()
    for label, x, y in series:
        ax.plot(x, y, lw=0.9, label=label)
    if xlim is not None:
        ax.set_xlim(*xlim)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def probe_figures(title: str, probe: str, time: np.ndarray, columns, quantity: str):
    """(history, amplitude spectrum) Figures of one probe's translations.

    ``quantity`` is ``"displacement"`` (ux, uy, uz in mm) or ``"acceleration"`` (ax, ay, az
    in m/s^2); ``columns`` maps ``"<probe>.<component>"`` to histories over ``time``.
    """
    names = ("ux", "uy", "uz") if quantity == "displacement" else ("ax", "ay", "az")
    unit = "mm" if quantity == "displacement" else "m/s$^2$"
    scale = 1e3 if quantity == "displacement" else 1.0
    dt = float(time[1] - time[0]) if len(time) > 1 else 1.0
    history = [(n, time, scale * np.asarray(columns[f"{probe}.{n}"])) for n in names]
    spectra = []
    for n in names:
        f, amp = amplitude_spectrum(np.asarray(columns[f"{probe}.{n}"]), dt)
        spectra.append((n, f, scale * amp))
    return (
        line_figure(history, "time (s)", f"{quantity} ({unit})", f"{title}\n{probe}: {quantity}"),
        line_figure(spectra, "frequency (Hz)", f"amplitude ({unit})",
                    f"{title}\n{probe}: {quantity} amplitude spectrum (Hann window)", xlim=(0, min(60.0, 0.5 / dt))),
    )
