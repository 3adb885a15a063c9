"""Routing without learning: the lattice search (A*, string pulling, R_min fillets,
``fpro.search.lattice``) and its routes as closed kappa/tau pipes
(``fpro.search.seeds``)."""

from fpro.search.lattice import (
    Centreline,
    SearchConfig,
    SearchRoute,
    fillet_polyline,
    route_search,
    route_search_all,
    segments_free,
    shortcut,
)
from fpro.search.seeds import (
    SEARCH_SEEDS,
    WIDE_SEARCH_MM,
    ClosedSeed,
    closed_search_seeds,
    free_space_seed,
    miss_figure,
    reference_route,
    shorten_seed,
)

__all__ = [
    "SEARCH_SEEDS",
    "WIDE_SEARCH_MM",
    "Centreline",
    "ClosedSeed",
    "SearchConfig",
    "SearchRoute",
    "closed_search_seeds",
    "fillet_polyline",
    "free_space_seed",
    "miss_figure",
    "reference_route",
    "route_search",
    "route_search_all",
    "segments_free",
    "shortcut",
    "shorten_seed",
]
