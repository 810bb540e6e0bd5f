"""Where the target is: P_Y (eq. 4.3) and its entropy H(Y) (eq. 4.4).

``Y`` is the cell of the target object, whose category ``c*`` is known. Only
cells never seen can hold it (a seen object would have been recognised — the
search ends when the target is visible), so ``P_Y`` lives on the set ``U`` of
unseen cells, proportional to the belief that the cell holds a ``c*``
object::

    P_Y(i) = P(X_i = c*) / sum_{j in U} P(X_j = c*)   for i in U, 0 elsewhere

When no unseen cell can hold ``c*`` under the belief the distribution falls
back to uniform over ``U`` (the prior gave no clue, the target is still
somewhere unseen). With ``U`` empty ``P_Y`` is all zeros and ``H(Y) = 0``.

    >>> marg = np.array([[0.5, 0.5], [0.2, 0.8], [1.0, 0.0]])
    >>> p = target_distribution(marg, 1, np.array([True, True, False]))
    >>> p.round(3).tolist(), round(entropy(p), 3)
    ([0.385, 0.615, 0.0], 0.666)
"""

from __future__ import annotations

import numpy as np


def target_distribution(marginals: np.ndarray, target_state: int,
                        unseen: np.ndarray) -> np.ndarray:
    """``P_Y`` over the cells, from the belief's marginals and the unseen-cell mask."""
    unseen = np.asarray(unseen, dtype=bool)
    q = np.where(unseen, marginals[:, target_state], 0.0)
    total = q.sum()
    if total > 0:
        return q / total
    n = int(unseen.sum())
    return unseen / n if n else np.zeros(len(unseen))


def entropy(p: np.ndarray) -> float:
    """``H = -sum p ln p`` in nats (0 ln 0 = 0)."""
    p = np.asarray(p, dtype=float)
    nz = p[p > 0]
    return float(-(nz * np.log(nz)).sum())
