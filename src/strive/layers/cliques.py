"""Maximum cliques and the iterative maximum-clique partition of the frontier graph.

STRIVE (paper §"Viewpoint Nodes") removes a *maximum* clique from the frontier visibility graph
``G_frontier``, then repeats on what is left, so every frontier segment ends in exactly one
clique. That is a partition of the nodes, unlike the overlapping maximal cliques that
:func:`networkx.find_cliques` lists (kept here as :func:`overlapping_maximal_cliques` for
comparison).

Maximum clique is NP-hard. :func:`max_clique` is an exact branch and bound (greedy colouring
bound, Tomita & Seki's MCQ, on Python-int bitsets) hidden in a private class. Its work is
bounded by ``max_steps`` work units (one per search node plus one per vertex coloured
there); :func:`iterative_max_cliques` shares one such budget
over the whole partition. When the budget runs out, the best clique found so far is used and the
rest of the graph is split by a greedy clique cover, so the result is still a partition into
cliques (only maximality of each removed clique is then no longer guaranteed).

On the shared ProcTHOR houses the frontier graphs of a region have at most a few dozen nodes and
every search finishes in well under the default budget (see ``docs/viewpoints.md``).

>>> import networkx as nx
>>> G = nx.Graph([(0, 1), (1, 2), (0, 2), (2, 3), (3, 4)])
>>> sorted(max_clique(G))
[0, 1, 2]
>>> [sorted(c) for c in iterative_max_cliques(G)]
[[0, 1, 2], [3, 4]]
"""

from __future__ import annotations

import logging
from collections.abc import Hashable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from strive.core.checks import check_int

if TYPE_CHECKING:
    import networkx as nx

__all__ = [
    "DEFAULT_MAX_STEPS",
    "CliquePartition",
    "clique_partition",
    "greedy_clique_partition",
    "iterative_max_cliques",
    "max_clique",
    "overlapping_maximal_cliques",
]

logger = logging.getLogger(__name__)

#: Default work budget (search nodes + vertices coloured) for one :func:`iterative_max_cliques`
#: call. At about 0.3-0.5 µs per unit this caps the whole partition of a 300-node graph at about
#: 50 ms on one core, greedy cover included (measured by ``strive bench viewpoints``).
DEFAULT_MAX_STEPS = 50_000


def _bits(mask: int) -> list[int]:
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


class _BudgetExceeded(Exception):
    pass


class _MaxCliqueSearch:
    """Branch and bound for one maximum clique over bitset adjacency ``adj`` (MCQ).

    Vertices are the bit positions. ``steps`` counts work: one per search node plus one per
    candidate vertex coloured there; once it would pass ``budget`` the search stops and
    ``exact`` becomes ``False``.
    """

    def __init__(self, adj: list[int], candidates: int, budget: int) -> None:
        self.adj = adj
        self.budget = budget
        self.steps = 0
        self.exact = True
        self.best = _greedy_clique(adj, candidates)
        self.best_size = self.best.bit_count()
        self.candidates = candidates

    def run(self) -> int:
        try:
            self._expand(0, 0, self.candidates)
        except _BudgetExceeded:
            self.exact = False
        return self.best

    def _colour_sort(self, p: int) -> tuple[list[int], list[int]]:
        adj = self.adj
        order: list[int] = []
        colours: list[int] = []
        uncoloured = p
        colour = 0
        while uncoloured:
            colour += 1
            q = uncoloured
            while q:
                low = q & -q
                v = low.bit_length() - 1
                q &= ~adj[v] & ~low
                uncoloured &= ~low
                order.append(v)
                colours.append(colour)
        return order, colours

    def _expand(self, r: int, r_size: int, p: int) -> None:
        self.steps += 1 + p.bit_count()
        if self.steps > self.budget:
            raise _BudgetExceeded
        order, colours = self._colour_sort(p)
        adj = self.adj
        for i in range(len(order) - 1, -1, -1):
            if r_size + colours[i] <= self.best_size:
                return
            v = order[i]
            bit = 1 << v
            new_r = r | bit
            new_p = p & adj[v]
            if new_p == 0:
                if r_size + 1 > self.best_size:
                    self.best = new_r
                    self.best_size = r_size + 1
            else:
                self._expand(new_r, r_size + 1, new_p)
            p &= ~bit


def _greedy_clique(adj: list[int], candidates: int) -> int:
    """A maximal clique inside ``candidates``: repeatedly add the vertex with most candidate
    neighbours (lowest index on ties)."""
    clique = 0
    cand = candidates
    while cand:
        best_v = -1
        best_deg = -1
        for v in _bits(cand):
            d = (adj[v] & cand).bit_count()
            if d > best_deg:
                best_v, best_deg = v, d
        clique |= 1 << best_v
        cand &= adj[best_v]
    return clique


def _to_bitsets(G: nx.Graph) -> tuple[list[Hashable], list[int]]:
    nodes = list(G.nodes)
    index = {n: i for i, n in enumerate(nodes)}
    adj = [0] * len(nodes)
    for u, v in G.edges:
        if u == v:
            continue
        iu, iv = index[u], index[v]
        adj[iu] |= 1 << iv
        adj[iv] |= 1 << iu
    return nodes, adj


@dataclass(frozen=True)
class CliquePartition:
    """Result of :func:`clique_partition`.

    Attributes
    ----------
    cliques : list of frozenset
        Disjoint cliques covering every node, in removal order (largest first while exact).
    exact : bool
        Every removed clique was a proven maximum clique of the graph left at that point.
    steps : int
        Branch-and-bound work units used.
    """

    cliques: list[frozenset[Hashable]]
    exact: bool
    steps: int


def max_clique(G: nx.Graph, *, max_steps: int | None = None) -> frozenset[Hashable]:
    """One maximum clique of ``G`` (exact unless ``max_steps`` runs out).

    Parameters
    ----------
    G : networkx.Graph
        Undirected graph; self-loops are ignored.
    max_steps : int, optional
        Work budget (search nodes + vertices coloured); ``None`` searches to the end. When exhausted, the largest
        clique found so far is returned (a clique, not necessarily maximum).

    Returns
    -------
    frozenset
        Nodes of the clique; empty for an empty graph.

    Examples
    --------
    >>> import networkx as nx
    >>> sorted(max_clique(nx.complete_graph(4)))
    [0, 1, 2, 3]
    """
    budget = 1 << 62 if max_steps is None else check_int(max_steps, "max_steps", minimum=0)
    nodes, adj = _to_bitsets(G)
    if not nodes:
        return frozenset()
    search = _MaxCliqueSearch(adj, (1 << len(nodes)) - 1, budget)
    best = search.run()
    return frozenset(nodes[i] for i in _bits(best))


def greedy_clique_partition(G: nx.Graph) -> list[frozenset[Hashable]]:
    """Partition the nodes of ``G`` into cliques greedily (fast, not optimal).

    Each step grows a maximal clique from the remaining vertex of highest remaining degree.

    >>> import networkx as nx
    >>> [sorted(c) for c in greedy_clique_partition(nx.path_graph(3))]
    [[0, 1], [2]]
    """
    nodes, adj = _to_bitsets(G)
    remaining = (1 << len(nodes)) - 1
    out: list[frozenset[Hashable]] = []
    while remaining:
        c = _greedy_clique(adj, remaining)
        out.append(frozenset(nodes[i] for i in _bits(c)))
        remaining &= ~c
    return out


def clique_partition(G: nx.Graph, *, max_steps: int = DEFAULT_MAX_STEPS) -> CliquePartition:
    """Iterative maximum-clique removal with a shared search budget.

    Connected components are handled independently (a clique never spans two). Within a
    component a maximum clique is found, removed, and the search repeats on the remaining
    nodes until none remain. Once ``max_steps`` work units are spent, the clique in hand is
    used and the rest is covered by :func:`greedy_clique_partition`-style greedy cliques.

    Parameters
    ----------
    G : networkx.Graph
    max_steps : int
        Total branch-and-bound budget for the call.

    Returns
    -------
    CliquePartition
    """
    import networkx as nx

    budget = check_int(max_steps, "max_steps", minimum=0)
    nodes, adj = _to_bitsets(G)
    index = {n: i for i, n in enumerate(nodes)}
    components = sorted(
        (sum(1 << index[n] for n in comp) for comp in nx.connected_components(G)),
        key=lambda m: (-m.bit_count(), (m & -m).bit_length()),
    )
    found: list[int] = []
    steps = 0
    exact = True
    for comp in components:
        remaining = comp
        while remaining:
            if exact:
                search = _MaxCliqueSearch(adj, remaining, budget - steps)
                c = search.run()
                steps += min(search.steps, budget - steps)
                if not search.exact:
                    exact = False
                    logger.warning(
                        "maximum-clique budget of %d steps exhausted on a %d-node graph; "
                        "covering the rest greedily",
                        budget,
                        len(nodes),
                    )
            else:
                c = _greedy_clique(adj, remaining)
            found.append(c)
            remaining &= ~c
    if exact:
        # Removal order within a component is already by size; order globally by size too.
        found.sort(key=lambda m: -m.bit_count())
    cliques = [frozenset(nodes[i] for i in _bits(c)) for c in found]
    return CliquePartition(cliques=cliques, exact=exact, steps=steps)


def iterative_max_cliques(
    G: nx.Graph, *, max_steps: int = DEFAULT_MAX_STEPS
) -> list[frozenset[Hashable]]:
    """Partition ``G``'s nodes by repeatedly removing a maximum clique (STRIVE Alg. 1).

    Every node ends in exactly one clique. Exact while the search budget ``max_steps`` lasts
    (see :func:`clique_partition`); then greedy cliques cover the rest.

    Parameters
    ----------
    G : networkx.Graph
    max_steps : int
        Total branch-and-bound work budget.

    Returns
    -------
    list of frozenset
        Disjoint cliques covering all nodes; an empty list for an empty graph.

    Examples
    --------
    >>> import networkx as nx
    >>> G = nx.Graph([("a", "b"), ("b", "c")])
    >>> G.add_node("d")
    >>> [sorted(c) for c in iterative_max_cliques(G)]
    [['a', 'b'], ['c'], ['d']]
    """
    return clique_partition(G, max_steps=max_steps).cliques


def overlapping_maximal_cliques(G: nx.Graph) -> list[frozenset[Hashable]]:
    """All maximal cliques of ``G`` (they may overlap), largest first.

    The shortcut the paper's method is compared against: one viewpoint per maximal clique.

    >>> import networkx as nx
    >>> G = nx.Graph([(0, 1), (1, 2)])
    >>> [sorted(c) for c in overlapping_maximal_cliques(G)]
    [[0, 1], [1, 2]]
    """
    import networkx as nx

    nodes = list(G.nodes)
    index = {n: i for i, n in enumerate(nodes)}
    cliques = [frozenset(c) for c in nx.find_cliques(G)]
    cliques.sort(key=lambda c: (-len(c), sorted(index[n] for n in c)))
    return cliques
