"""Type aliases for geometry passed between layers (positions, joint vectors).

Positions travel as tuples in tree files and as numpy arrays in code; both are
accepted wherever a :data:`Point` is.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

# A position, direction or joint vector: a sequence of floats or a numpy array.
Point = Sequence[float] | NDArray[np.floating[Any]]
