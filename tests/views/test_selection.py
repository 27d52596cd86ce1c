"""View selection: greedy set cover, component joining, the exact optimum for comparison."""

from __future__ import annotations

from vgact.views.selection import connect, greedy_cover, optimal_cover, view_graph

# The paper's studio: kitchen (sink 0, stove 1, fridge 2), bed corner (bed 5, nightstand 6),
# living corner (sofa 11, tv 12, tea_table 13). Four views, as in its few-shot sample:
# view 0 the kitchen, view 1 kitchen and living room, view 2 the bed corner, view 3 bed and tv.
STUDIO = [
    {"object_0-sink", "object_1-stove", "object_2-fridge"},
    {"object_2-fridge", "object_11-sofa", "object_13-tea_table"},
    {"object_5-bed", "object_6-nightstand"},
    {"object_6-nightstand", "object_12-tv", "object_11-sofa"},
]


def test_greedy_takes_most_new_objects_first():
    chosen = greedy_cover(STUDIO)
    assert set().union(*(STUDIO[i] for i in chosen)) == set().union(*STUDIO)
    # three-object views tie; the lowest index wins; then view 3 adds three new objects; views 1
    # and 2 then add one each, and the tie goes to the view with more marks (1).
    assert chosen == [0, 3, 1, 2]


def test_greedy_on_classic_counterexample_is_within_bound():
    # Greedy picks the big middle set first, then needs two more; the optimum is two sets.
    cover = [set(range(0, 7)), set(range(7, 14)), {0, 1, 2, 7, 8, 9, 10, 11}, {3, 4, 5, 6, 12, 13}]
    g = greedy_cover(cover)
    opt = optimal_cover(cover)
    assert len(opt) == 2 and len(g) >= len(opt)
    assert set().union(*(cover[i] for i in g)) == set(range(14))


def test_connect_joins_components_with_most_shared():
    # Views 0 and 2 cover everything but share nothing; 1 and 3 both bridge, 3 shares more.
    cover = [{"a", "b"}, {"b", "c"}, {"c", "d"}, {"a", "b", "c", "d"}]
    chosen = [0, 2]
    added = connect(chosen, cover)
    assert added == [3]
    g = view_graph(chosen + added, cover)
    assert len(list(__import__("networkx").connected_components(g))) == 1


def test_connect_studio_gives_one_component():
    chosen = greedy_cover(STUDIO)
    chosen += connect(chosen, STUDIO)
    g = view_graph(chosen, STUDIO)
    import networkx as nx

    assert nx.is_connected(g)
    assert g.edges[0, 1]["shared"] == ["object_2-fridge"]
    assert g.edges[2, 3]["shared"] == ["object_6-nightstand"]


def test_connect_leaves_what_no_view_can_join():
    cover = [{"a"}, {"b"}, {"c"}]
    assert connect([0, 1, 2], cover) == []


def test_optimal_cover_is_minimal():
    cover = [{1, 2, 3}, {3, 4}, {4, 5, 6}, {1, 6}, {2, 5}]
    opt = optimal_cover(cover)
    assert len(opt) == 2 and set().union(*(cover[i] for i in opt)) == {1, 2, 3, 4, 5, 6}
