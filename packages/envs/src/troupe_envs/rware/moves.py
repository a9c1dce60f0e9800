"""Which robots move: the original's resolution of the graph of moves, over a batch of copies.

Each robot points from its cell to its target (its own cell unless it moves
forward and may).  Following the pointers from robot to robot, every chain
ends at a staying robot (nobody moves into it), in a cycle (a cycle of 3 or
more moves together; a head-on swap fails as a whole) or at an empty cell,
the chain's sink: of the robots whose chains end in one sink, the longest
chain moves and the other branches wait.  The original finds the longest
chain with networkx's ``dag_longest_path``; it is unique exactly when one
robot of the sink's tree lies deepest, and then it is that robot's path.
When several lie equally deep (a tie, rare), networkx's choice depends on the
order of the nodes in its subgraph copy, which :func:`networkx_node_rank`
reproduces; those copies are resolved one by one in Python.

Everything is done over the copies at once; loops run over the robots only
(following pointers at most ``n_agents`` times).
"""

from __future__ import annotations

import numpy as np


def resolve_moves(cell: np.ndarray, target: np.ndarray, ahead: np.ndarray, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """``[copies, n]`` cells, targets and the robot in each target cell (its index, or -1; read only for the
    robots that try to move) -> which robots move (``[copies, n]`` bool) and in which copies a tie between
    equally long chains was broken (``[copies]`` bool)."""
    copies, n = cell.shape
    moving = np.zeros((copies, n), bool)
    tie = np.zeros(copies, bool)
    mover = target != cell
    if not np.count_nonzero(mover):
        return moving, tie
    # the copies where every mover heads for an empty cell no other mover heads for: they all move
    shared = (target[:, :, None] == target[:, None, :]) & mover[:, :, None] & mover[:, None, :]
    plain = ~((mover & (ahead >= 0)).any(axis=1) | (shared.sum(axis=(1, 2)) > mover.sum(axis=1)))
    moving[plain] = mover[plain]
    rest = np.flatnonzero(~plain)
    if len(rest):
        moving[rest], tie[rest] = _resolve_graphs(cell[rest], target[rest], mover[rest], ahead[rest], cols)
    return moving, tie


def _resolve_graphs(
    cell: np.ndarray, target: np.ndarray, mover: np.ndarray, ahead: np.ndarray, cols: int
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`resolve_moves` for copies where some mover heads for a robot's cell or for another mover's target."""
    copies, n = cell.shape
    me = np.arange(n)
    # the next robot along the pointers; staying robots and heads (movers into an empty cell) point to themselves
    nxt = np.where(mover & (ahead >= 0), ahead, me)
    fixed = nxt == me
    rows = (np.arange(copies) * n)[:, None]  # robot j of copy c is entry c * n + j of the flattened arrays
    nxt_flat = (nxt + rows).ravel()
    start = np.arange(copies * n).reshape(copies, n)
    at = start  # where each robot's walk is after k steps, as flat indices
    depth = np.zeros((copies, n), np.int64)  # steps to the robot's staying robot or head
    back = np.zeros((copies, n), np.int64)  # the first k >= 1 at which the walk is back at its start
    for k in range(1, n + 1):
        depth += ~fixed.take(at)
        at = nxt_flat.take(at)
        back[(at == start) & (back == 0)] = k
    moving = back >= 3  # on a cycle of 3 or more
    # chains into a head, grouped by the empty cell they end in (their sink); cycles and staying robots: -1
    into_sink = fixed.take(at) & mover.take(at)
    sink = np.where(into_sink, target.take(at), -1)
    same = (sink[:, :, None] == sink[:, None, :]) & into_sink[:, :, None]
    depths = np.where(same, depth[:, None, :], -1)
    deepest = depths == depths.max(axis=2, keepdims=True)
    deepest &= same
    count = deepest.sum(axis=2)
    # each robot of a tree with one deepest robot moves when it lies on that robot's path to the sink
    walk = deepest.argmax(axis=2) + rows
    on_path = walk == start
    for _ in range(n - 1):
        walk = nxt_flat.take(walk)
        on_path |= walk == start
    moving |= into_sink & (count == 1) & on_path
    tied = into_sink & (count > 1)
    tie = tied.any(axis=1)
    for c in np.flatnonzero(tie).tolist():
        cells, targets = cell[c].tolist(), target[c].tolist()
        for s in set(sink[c, tied[c]].tolist()):
            moving[c, sink[c] == s] = False
            moving[c, _tied_chain(cells, targets, s, cols)] = True
    return moving, tie


def _tied_chain(cell: list[int], target: list[int], sink: int, cols: int) -> list[int]:
    """The robots of the longest chain into the empty cell ``sink`` that networkx picks among equally long ones:
    walking back from the sink, the branch holding the deepest robot, between such branches the one whose cell
    comes first in the node order of networkx's subgraph copy."""
    into: dict[int, list[int]] = {}  # cell -> the movers heading there, by index
    for i, (c, t) in enumerate(zip(cell, target)):
        if t != c:
            into.setdefault(t, []).append(i)
    height: dict[int, int] = {}

    def chain_length(k: int) -> int:  # k and the robots queueing behind it
        if k not in height:
            height[k] = 1 + max((chain_length(q) for q in into.get(cell[k], ())), default=0)
        return height[k]

    rank = networkx_node_rank(cell, target, sink, cols)
    chain = []
    c = sink
    while c in into:
        lengths = [chain_length(k) for k in into[c]]
        best = max(lengths)
        k = min((q for q, length in zip(into[c], lengths) if length == best), key=lambda q: rank[cell[q]])
        chain.append(k)
        c = cell[k]
    return chain


def networkx_node_rank(cell: list[int], target: list[int], sink: int, cols: int) -> dict[int, int]:
    """Rank of each cell of ``sink``'s component in the original's networkx subgraph copy.

    The original builds ``nx.DiGraph`` edges (start -> target) agent by agent
    with ``(x, y)`` tuple nodes, splits it with ``weakly_connected_components``
    and copies each part with ``G.subgraph(part).copy()``; for a part with
    fewer than half the graph's nodes that copy iterates a Python ``set`` of
    the tuples, otherwise the graph's insertion order.  ``dag_longest_path``
    then prefers, between equally long branches, the earlier node of that
    order.  Building the same sets the same way reproduces the order.
    """

    def node(c: int) -> tuple[int, int]:
        y, x = divmod(c, cols)
        return x, y

    order: dict[tuple[int, int], None] = {}
    succ: dict[tuple[int, int], dict] = {}
    pred: dict[tuple[int, int], dict] = {}
    for start_cell, target_cell in zip(cell, target):
        s, t = node(start_cell), node(target_cell)
        for v in (s, t):
            if v not in order:
                order[v] = None
                succ[v], pred[v] = {}, {}
        succ[s][t] = None
        pred[t][s] = None
    total = len(order)

    goal, seen_all, part = node(sink), set(), set()
    for v in order:
        if v not in seen_all:
            part = _plain_bfs(succ, pred, v, total - len(seen_all))
            seen_all.update(part)
            if goal in part:
                break
    members = set(n for n in part if n in order)
    ranked = [n for n in members if n in order] if 2 * len(members) < total else [n for n in order if n in members]
    return {y * cols + x: r for r, (x, y) in enumerate(ranked)}


def _plain_bfs(succ: dict, pred: dict, source: tuple[int, int], limit: int) -> set:
    """networkx's weakly-connected BFS, building its ``seen`` set in the same order."""
    seen = {source}
    level = [source]
    while level:
        this, level = level, []
        for v in this:
            for w in succ[v]:
                if w not in seen:
                    seen.add(w)
                    level.append(w)
            for w in pred[v]:
                if w not in seen:
                    seen.add(w)
                    level.append(w)
            if len(seen) == limit:
                return seen
    return seen
