"""Dense eigenvalues of the crease drive, to check the power iteration in CreaseForces against."""

from __future__ import annotations

import numpy as np

from origami_ros.sim.creases import CreaseForces, fold_angles_and_gradients


def largest_rate(creases: CreaseForces, weights: np.ndarray) -> float:
    """Largest eigenvalue of M^-1/2 (sum over creases of w g g^T) M^-1/2, by a dense solve over every
    vertex's x, y, z (patterns whose vertices all slide freely): rad^2/s^2 for spring weights, 1/s
    for dampers."""
    _, grad = fold_angles_and_gradients(creases.positions(), creases.table.vertices)
    count = len(creases.body_ids)
    matrix = np.zeros((3 * count, 3 * count))
    for c, quad in enumerate(creases.table.vertices):
        index = (3 * quad[:, None] + np.arange(3)).ravel()
        g = grad[c].ravel()
        matrix[np.ix_(index, index)] += weights[c] * np.outer(g, g)
    inv_sqrt_mass = 1.0 / np.sqrt(np.repeat(creases.model.body_mass[creases.body_ids], 3))
    return float(np.linalg.eigvalsh(inv_sqrt_mass[:, None] * matrix * inv_sqrt_mass[None, :]).max())
