"""Exchangeable categories: evidence sets that differ by renaming them share one solve.

Why: the thesis' prior (4.3.1) gives categories the same potentials when they
play the same role: in the shipped contexts Mugs & Glasses, Bowls and Plates
are interchangeable, and so are Breakfast Food and Breakfast Drinks. Swapping
two such categories maps every factor of eq. 4.1 to itself, and loopy BP's
equations commute with any state permutation that does (the update of a
message is a sum over states, its normalisation and the unary mask are
per state). So conditioning on "the object at w is a Bowl" gives the marginals
of "... is a Mug" with the two columns swapped. A categorize decision weighs
N_c outcomes per object; with these classes it needs one solve per class.

:func:`canonical` renames the categories of an evidence set, within each
class, in the order the cells first mention them; the solver solves the
canonical set and permutes the marginals back, so a belief remains a function
of its evidence alone, whatever was solved before.

    >>> from bt_clutter.cooccurrence.model import ContextModel
    >>> from bt_clutter.cooccurrence.mrf import grid_mrf
    >>> mrf = grid_mrf(ContextModel.build(["A", "B", "C"], groups=[["A", "B"]]), 2, 2)
    >>> exchangeable_classes(mrf)
    ((1, 2),)
    >>> e, sigma = canonical(Evidence({3: 2, 1: 0}), ((1, 2),), 4)
    >>> e.key(), sigma.tolist()
    ((((1, 0), (3, 1)), ()), [0, 2, 1, 3])
"""

from __future__ import annotations

import numpy as np

from bt_clutter.cooccurrence.evidence import Evidence
from bt_clutter.cooccurrence.mrf import PairwiseMRF


def exchangeable_classes(mrf: PairwiseMRF) -> tuple[tuple[int, ...], ...]:
    """Classes (two or more states, never the free state 0) within which swapping any two
    states leaves every factor table unchanged, exactly."""
    n = mrf.n_states
    parent = list(range(n))

    def root(a: int) -> int:
        while parent[a] != a:
            a = parent[a]
        return a

    for a in range(1, n):
        for b in range(a + 1, n):
            perm = np.arange(n)
            perm[[a, b]] = b, a
            if all(np.array_equal(t[np.ix_(perm, perm)], t) for t in mrf.tables):
                parent[root(b)] = root(a)  # transpositions compose: the class is one orbit
    classes: dict[int, list[int]] = {}
    for a in range(1, n):
        classes.setdefault(root(a), []).append(a)
    return tuple(tuple(c) for c in classes.values() if len(c) > 1)


def canonical(evidence: Evidence, classes: tuple[tuple[int, ...], ...], n_states: int
              ) -> tuple[Evidence, np.ndarray]:
    """``(canonical evidence, sigma)``: the categories renamed by ``sigma`` (an array over
    states, ``sigma[q]`` the new name of ``q``), so that within each class the cells, in
    index order, mention the class's states in ascending order. The marginals of
    ``evidence`` are the canonical one's ``[:, sigma]``."""
    sigma = np.arange(n_states)
    known = sorted(evidence.known.items())
    for cls in classes:
        order: list[int] = []
        for _, q in known:
            if q in cls and q not in order:
                order.append(q)
        order += [q for q in cls if q not in order]
        sigma[order] = cls
    renamed = {cell: int(sigma[q]) for cell, q in known}
    return Evidence(renamed, evidence.occupied), sigma
