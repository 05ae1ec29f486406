"""Tests of strive.layers.cliques: exact maximum clique and the iterative partition."""

from __future__ import annotations

import itertools
import logging

import networkx as nx
import pytest
from hypothesis import given
from hypothesis import strategies as st

from strive.core.errors import InputError
from strive.layers.cliques import (
    clique_partition,
    greedy_clique_partition,
    iterative_max_cliques,
    max_clique,
    overlapping_maximal_cliques,
)


@st.composite
def graphs(draw: st.DrawFn, max_nodes: int = 12) -> nx.Graph:
    n = draw(st.integers(0, max_nodes))
    pairs = list(itertools.combinations(range(n), 2))
    mask = draw(st.lists(st.booleans(), min_size=len(pairs), max_size=len(pairs)))
    G = nx.Graph()
    G.add_nodes_from(range(n))
    G.add_edges_from(p for p, keep in zip(pairs, mask, strict=True) if keep)
    return G


def is_clique(G: nx.Graph, nodes: frozenset[object]) -> bool:
    return all(G.has_edge(u, v) for u, v in itertools.combinations(nodes, 2))


def brute_force_max_size(G: nx.Graph) -> int:
    nodes = list(G.nodes)
    for k in range(len(nodes), 0, -1):
        if any(is_clique(G, frozenset(c)) for c in itertools.combinations(nodes, k)):
            return k
    return 0


def assert_partition(G: nx.Graph, cliques: list[frozenset[object]]) -> None:
    seen: list[object] = [n for c in cliques for n in c]
    assert sorted(seen, key=repr) == sorted(G.nodes, key=repr)  # every node exactly once
    assert len(seen) == len(set(seen))
    assert all(c and is_clique(G, c) for c in cliques)


@given(graphs())
def test_max_clique_agrees_with_brute_force(G: nx.Graph) -> None:
    c = max_clique(G)
    assert is_clique(G, c)
    assert len(c) == brute_force_max_size(G)


@given(graphs())
def test_iterative_partition_removes_a_maximum_clique_each_time(G: nx.Graph) -> None:
    part = clique_partition(G)
    assert part.exact
    assert_partition(G, part.cliques)
    # replay the removal: each clique is a maximum clique of what was left
    left = G.copy()
    for c in sorted(part.cliques, key=len, reverse=True):
        comp = next(k for k in nx.connected_components(left) if c <= k)
        assert len(c) == brute_force_max_size(left.subgraph(comp))
        left.remove_nodes_from(c)


@given(graphs(max_nodes=30))
def test_max_clique_size_matches_networkx(G: nx.Graph) -> None:
    _, weight = nx.max_weight_clique(G, weight=None)
    assert len(max_clique(G)) == weight


@given(graphs(max_nodes=40), st.integers(0, 200))
def test_budget_fallback_still_partitions(G: nx.Graph, budget: int) -> None:
    part = clique_partition(G, max_steps=budget)
    assert_partition(G, part.cliques)
    assert part.steps <= budget


def test_exhausted_budget_is_reported_and_logged(caplog: pytest.LogCaptureFixture) -> None:
    G = nx.gnp_random_graph(60, 0.5, seed=3)
    with caplog.at_level(logging.WARNING, logger="strive.layers.cliques"):
        part = clique_partition(G, max_steps=10)
    assert not part.exact
    assert "budget" in caplog.text
    assert_partition(G, part.cliques)


def test_partition_of_a_known_graph() -> None:
    # two triangles joined by a bridge, plus an isolated node
    G = nx.Graph([(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (4, 5), (3, 5)])
    G.add_node(6)
    assert [sorted(c) for c in iterative_max_cliques(G)] == [[0, 1, 2], [3, 4, 5], [6]]


def test_partition_differs_from_overlapping_maximal_cliques() -> None:
    G = nx.Graph([(0, 1), (1, 2), (0, 2), (2, 3)])
    assert [sorted(c) for c in overlapping_maximal_cliques(G)] == [[0, 1, 2], [2, 3]]
    assert [sorted(c) for c in iterative_max_cliques(G)] == [[0, 1, 2], [3]]


def test_complete_graph_of_300_nodes_is_one_clique() -> None:
    part = clique_partition(nx.complete_graph(300))
    assert part.exact
    assert [len(c) for c in part.cliques] == [300]


def test_any_hashable_labels_and_empty_graph() -> None:
    G = nx.Graph([("a", ("b", 1)), (("b", 1), 3.5)])
    assert_partition(G, iterative_max_cliques(G))
    assert iterative_max_cliques(nx.Graph()) == []
    assert max_clique(nx.Graph()) == frozenset()


@given(graphs(max_nodes=20))
def test_greedy_partition_is_a_partition(G: nx.Graph) -> None:
    assert_partition(G, greedy_clique_partition(G))


def test_input_graph_is_not_modified() -> None:
    G = nx.gnp_random_graph(15, 0.4, seed=1)
    before = (sorted(G.nodes), sorted(G.edges))
    iterative_max_cliques(G)
    assert (sorted(G.nodes), sorted(G.edges)) == before


def test_negative_budget_is_rejected() -> None:
    with pytest.raises(InputError, match="max_steps must be >= 0"):
        clique_partition(nx.Graph(), max_steps=-1)
    with pytest.raises(InputError, match="max_steps must be >= 0"):
        max_clique(nx.Graph(), max_steps=-5)
