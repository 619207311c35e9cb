"""Natural frequencies and mode shapes of the mean-stiffness system (MODEL.md §10.9).

The undamped generalised eigenproblem ``K_mean phi = omega^2 M phi``, solved with
:func:`scipy.linalg.eigh`. The train has one free rigid-body rotation (all ``theta_z`` free); it
shows as a zero frequency and is flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from geardyn.dynamics.model import DynamicModel

__all__ = ["Modes", "mesh_harmonic_modes", "modal_analysis"]


@dataclass(frozen=True)
class Modes:
    """Modes of a :class:`DynamicModel`.

    Attributes
    ----------
    frequency : ndarray, shape (n,)
        Natural frequencies [Hz], ascending.
    shapes : ndarray, shape (n, n)
        Mass-normalised mode shapes as columns.
    kinetic_fraction : ndarray, shape (n, n)
        Share of each DOF in each mode's kinetic energy, ``m_i phi_i^2`` (columns sum to 1).
    dof_names : list of str
    rigid : ndarray of bool
        Modes below 1e-6 of the highest frequency (the free rotation of the train; its computed
        frequency is round-off of order ``sqrt(eps) f_max``).
    """

    frequency: np.ndarray
    shapes: np.ndarray
    kinetic_fraction: np.ndarray
    dof_names: list
    rigid: np.ndarray

    def dominant(self, mode: int, count: int = 3) -> list[tuple[str, float]]:
        """The ``count`` DOFs with the largest kinetic-energy share in a mode."""
        frac = self.kinetic_fraction[:, mode]
        order = np.argsort(frac)[::-1][:count]
        return [(self.dof_names[i], float(frac[i])) for i in order]

    def nearest(self, frequency: float) -> int:
        """Index of the elastic mode nearest to ``frequency`` [Hz]."""
        elastic = np.nonzero(~self.rigid)[0]
        return int(elastic[np.argmin(np.abs(self.frequency[elastic] - frequency))])


def modal_analysis(model: DynamicModel) -> Modes:
    """Modes of the mean-stiffness, undamped system of ``model``."""
    K = model.mean_stiffness_matrix()
    M = np.diag(model.mass)
    w2, phi = scipy.linalg.eigh(K, M)
    freq = np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)
    ke = model.mass[:, None] * phi**2
    frac = ke / ke.sum(axis=0, keepdims=True)
    return Modes(freq, phi, frac, list(model.dof_names), freq < max(1e-3, 1e-6 * freq.max()))


def mesh_harmonic_modes(modes: Modes, mesh_frequencies: dict[str, float], harmonics: int = 5) -> list[dict]:
    """The elastic mode nearest to each of the first ``harmonics`` harmonics of each stage's mesh frequency.

    Parameters
    ----------
    modes : Modes
    mesh_frequencies : dict
        Stage name -> mesh frequency [Hz].

    Returns
    -------
    list of dict
        ``stage``, ``harmonic``, ``frequency_Hz``, ``nearest_mode`` (1-based), ``nearest_mode_Hz``.
    """
    rows = []
    for name, fm in mesh_frequencies.items():
        for h in range(1, harmonics + 1):
            j = modes.nearest(h * fm)
            rows.append({"stage": name, "harmonic": h, "frequency_Hz": h * fm, "nearest_mode": j + 1,
                         "nearest_mode_Hz": float(modes.frequency[j])})
    return rows
