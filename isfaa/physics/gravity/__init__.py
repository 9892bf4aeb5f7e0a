"""Self-gravity behind one interface: ``accelerations(pos, mass, eps, periods) -> (acc, phi)``.

``make_gravity("direct" | "tree", ...)`` picks the solver: O(N^2) direct summation (2D and
3D, nearest-image periodic) or the O(N log N) Barnes-Hut tree (3D, open boundaries).
"""
from .direct import JACOBIANS, DirectGravity, SoftenedGravity
from .softening import SofteningTable, softening_table
from .tree import DEFAULT_OPENING_ANGLE, TreeGravity

SOLVERS = ("direct", "tree")

__all__ = ["JACOBIANS", "DirectGravity", "SoftenedGravity", "SofteningTable", "TreeGravity", "make_gravity",
           "softening_table", "SOLVERS"]


def make_gravity(solver: str, kernel, g_const: float = 1.0, softening: float | None = None,
                 opening_angle: float = DEFAULT_OPENING_ANGLE, *, fallback_to_direct: bool = False,
                 jacobian: str = "near", grad_h_terms: bool = True):
    """The gravity solver named ``solver`` ("direct" or "tree").

    ``opening_angle`` is used by the tree only; ``jacobian``: the Newton matrix's gravity
    blocks (``"near"`` | ``"spherical"``, ``SoftenedGravity``); ``grad_h_terms``: the adaptive
    softening's energy-conserving force (``softening_terms.py``).  The tree is 3D only: for a 2D kernel it
    raises, unless ``fallback_to_direct`` asks for DirectGravity instead.
    """
    if solver == "direct":
        return DirectGravity(kernel, g_const, softening, jacobian=jacobian, grad_h_terms=grad_h_terms)
    if solver == "tree":
        if kernel.dim != 3 and fallback_to_direct:
            return DirectGravity(kernel, g_const, softening, jacobian=jacobian, grad_h_terms=grad_h_terms)
        return TreeGravity(kernel, g_const, softening, opening_angle, jacobian=jacobian, grad_h_terms=grad_h_terms)
    raise ValueError(f"unknown gravity solver {solver!r}; allowed: {', '.join(repr(s) for s in SOLVERS)}")
