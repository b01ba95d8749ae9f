"""The names of the station optimisers, as data that loads nothing.

``esig optimize --method`` offers these names without importing the solvers (CasADi, SciPy),
so that ``esig --help`` stays fast; :data:`stations.methods.METHODS` maps each name to its
function, in this order, and a test checks that the two agree.
"""

from __future__ import annotations

#: Every method, in the order of :data:`stations.methods.METHODS` and of ``--method``.
METHOD_NAMES = (
    "timing",
    "mean",
    "makespan",
    "makespan-cpsat",
    "normal",
    "mean+normal",
    "makespan+normal",
    "complete",
)

#: The methods that take a probability γ and check their result by Monte Carlo.
STOCHASTIC_METHODS = ("normal", "mean+normal", "makespan+normal", "complete")
