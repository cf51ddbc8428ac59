"""PNG plots of transient histories and their amplitude spectra (matplotlib, Agg backend)."""

from __future__ import annotations

import os

import numpy as np

from hullvib.io_utils import atomic_path

from .spectra import amplitude_spectrum

G = 9.80665


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")


def _line_figure(path: str, series, xlabel: str, ylabel: str, title: str, xlim=None) -> str:
    """One PNG of labelled (x, y) curves, written atomically."""
    plt = _figure()
    fig, ax = plt.subplots(figsize=(8, 4.2))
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
    _save(fig, path)
    plt.close(fig)
    return path


def plot_probe(folder: str, title: str, probe: str, time: np.ndarray, columns: dict, quantity: str) -> list[str]:
    """History and amplitude spectrum of one probe's translations (quantity 'displacement' or 'acceleration')."""
    names = ("ux", "uy", "uz") if quantity == "displacement" else ("ax", "ay", "az")
    unit = "mm" if quantity == "displacement" else "m/s$^2$"
    scale = 1e3 if quantity == "displacement" else 1.0
    dt = float(time[1] - time[0]) if len(time) > 1 else 1.0
    history = [(n, time, scale * np.asarray(columns[f"{probe}.{n}"])) for n in names]
    spectra = []
    for n in names:
        f, amp = amplitude_spectrum(np.asarray(columns[f"{probe}.{n}"]), dt)
        spectra.append((n, f, scale * amp))
    return [
        _line_figure(os.path.join(folder, f"{probe}_{quantity}.png"), history, "time (s)",
                     f"{quantity} ({unit})", f"{title}\n{probe}: {quantity}"),
        _line_figure(os.path.join(folder, f"{probe}_{quantity}_spectrum.png"), spectra, "frequency (Hz)",
                     f"amplitude ({unit})", f"{title}\n{probe}: {quantity} amplitude spectrum (Hann window)",
                     xlim=(0, min(60.0, 0.5 / dt))),
    ]
