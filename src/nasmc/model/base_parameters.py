"""Base (identifiable) inertial parameters, found by pivoted QR of stacked regressors.

Many of the 10·bodies standard parameters never affect the joint torques (the first body turns
about one axis only) or affect them only in fixed combinations. The base parameters are a
minimal set of such combinations: Y θ = Y_base θ_base for every state, with θ_base = E θ.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import scipy.linalg
from numpy.typing import NDArray

from ..errors import ParameterError

if TYPE_CHECKING:
    from .robot import Robot


@dataclass(frozen=True)
class BaseParameters:
    """The map between standard and base parameters of one robot.

    Attributes:
        columns: Indices of the standard parameters kept as base columns, shape (r,).
        matrix: E, shape (r, 10·bodies): θ_base = E θ.
        names: A readable name per base parameter, e.g. ``"joint2.m + 0.36·joint2.Iyy"``.
        rank: r, the number of base parameters.
    """

    columns: NDArray[np.int64]
    matrix: NDArray[np.float64]
    names: tuple[str, ...]

    @property
    def rank(self) -> int:
        """Number of base parameters."""
        return len(self.columns)

    def reduce_regressor(self, regressor: npt.ArrayLike) -> NDArray[np.float64]:
        """Y_base from the full regressor Y: its base columns, shape (ndof, r)."""
        return np.asarray(regressor, dtype=float)[:, self.columns]

    def from_standard(self, theta: npt.ArrayLike) -> NDArray[np.float64]:
        """θ_base = E θ, shape (r,)."""
        return self.matrix @ np.asarray(theta, dtype=float)


def base_parameters(robot: Robot, samples: int = 40, seed: int = 0, tolerance: float = 1e-8) -> BaseParameters:
    """Find the base parameters of a robot.

    Stacks regressors Y(q, dq, dq_r, ddq_r) at seeded random states into W, and factors
    W P = Q R with column pivoting. The rank r is the number of diagonal entries of R above
    ``tolerance`` times the largest. With R = [[R1, R2], [0, 0]], the dependent columns are
    W_2 = W_1 β, β = R1⁻¹ R2, so W θ = W_1 (θ_1 + β θ_2) and E = [I β] (columns permuted back).

    Args:
        robot: The robot.
        samples: Number of random states stacked (at least one row per parameter is wise).
        seed: Seed of the random states.
        tolerance: Relative threshold on |R_ii| for the rank.

    Returns:
        The base parameters.
    """
    if samples < 1:
        raise ParameterError("samples", samples, "stack at least one state")
    if not 0 < tolerance < 1:
        raise ParameterError("tolerance", tolerance, "use a relative tolerance in (0, 1), e.g. 1e-8")
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(max(samples, robot.parameter_count // robot.ndof + 1)):
        q, dq, ddq = robot.random_state(rng, scale=2.0)
        dq_r = 2.0 * rng.standard_normal(robot.ndof)
        rows.append(robot.regressor(q, dq, dq_r, ddq))
    stacked = np.vstack(rows)  # (samples·ndof, 10·bodies)
    norms = np.linalg.norm(stacked, axis=0)
    # Columns at rounding level are parameters with no effect at all; scaling them up would turn
    # noise into a spurious base parameter.
    active = np.flatnonzero(norms > 1e-10 * norms.max())
    scaled = stacked[:, active] / norms[active]
    _, r_factor, pivots = scipy.linalg.qr(scaled, mode="economic", pivoting=True)
    diagonal = np.abs(np.diag(r_factor))
    rank = int(np.sum(diagonal > tolerance * diagonal[0]))
    # In scaled columns: W_d / s_d = (W_i / s_i) β_s, so W_d = W_i diag(1/s_i) β_s diag(s_d).
    beta_scaled = scipy.linalg.solve_triangular(r_factor[:rank, :rank], r_factor[:rank, rank:])
    independent, dependent = active[pivots[:rank]], active[pivots[rank:]]
    beta = beta_scaled / norms[independent][:, None] * norms[dependent][None, :]
    beta[np.abs(beta) < 1e-10] = 0.0
    order = np.argsort(independent)
    independent, beta = independent[order], beta[order]
    matrix = np.zeros((rank, robot.parameter_count))
    matrix[np.arange(rank), independent] = 1.0
    matrix[:, dependent] = beta
    names = robot.parameter_names
    labels = []
    for row in range(rank):
        terms = [names[independent[row]]]
        for k, column in enumerate(dependent):
            if beta[row, k] != 0.0:
                terms.append(f"{beta[row, k]:+.6g}·{names[column]}")
        labels.append(" ".join(terms))
    return BaseParameters(columns=independent.astype(np.int64), matrix=matrix, names=tuple(labels))
