"""Checks that networkx reads the node-link JSON written by dynmesh-graph.

Usage: python check_networkx.py PATH
PATH: the fixture written by `cargo test -p dynmesh-graph --test json`
(`writes_the_networkx_fixture`: $CARGO_TARGET_TMPDIR/dynmesh_graph_networkx_fixture.json,
i.e. <target-dir>/tmp/dynmesh_graph_networkx_fixture.json).

Loads it with plain `nx.node_link_graph(json.load(f))` (no keyword
arguments) with warnings turned into errors, and asserts the graph and its
node attributes. Usable as a script or from pytest (`check(path)`).
"""

import json
import sys
import warnings

import networkx as nx


def check(path):
    with open(path) as f:
        data = json.load(f)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = nx.node_link_graph(data)
    assert isinstance(g, nx.MultiGraph) and not g.is_directed(), type(g)
    assert sorted(g.nodes) == [0, 1, 2, 3], list(g.nodes)
    assert g.number_of_edges() == 4, g.number_of_edges()
    assert g.number_of_edges(1, 2) == 2, "double arc 1-2 kept"
    assert sorted(g.edges(keys=True)) == [(0, 1, 0), (1, 2, 0), (1, 2, 1), (2, 3, 0)]
    for i in range(4):
        a = g.nodes[i]
        assert a["pos"] == [float(i), 0.5 * i, -1.0], a
        assert a["bin"] == 10 * i, a
        assert a["f_value"] == 1.25 * i, a
        assert a["vertices"] == list(range(100, 101 + i)), a
        assert a["n_vertices"] == i + 1, a
    assert g.nodes[0]["label"] == "base"
    assert g.nodes[3]["label"] == "tip"
    assert "label" not in g.nodes[1] and "label" not in g.nodes[2]
    # Cycles: the double arc is one loop (betti_1 = E - V + C).
    assert g.number_of_edges() - g.number_of_nodes() + nx.number_connected_components(g) == 1
    return g


if __name__ == "__main__":
    check(sys.argv[1])
    print(f"ok: networkx {nx.__version__} reads {sys.argv[1]}")
