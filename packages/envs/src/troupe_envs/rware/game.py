"""The rules of the multi-robot warehouse: moving, turning, loading, delivering.

State lives in flat Python lists over the cells (``cell = y * cols + x``):
which agent (``agent_at``) and which shelf (``shelf_at``, carried shelves
included) is where.  Random draws replay the original ``rware`` 2.0.0 call for
call, so the same seed gives the same start and the same requests.
"""

from __future__ import annotations

import numpy as np

from troupe_envs.rware.config import RWAREConfig
from troupe_envs.rware.layout import Layout

NOOP, FORWARD, LEFT, RIGHT, TOGGLE_LOAD = range(5)
ACTION_NAMES = ("NOOP", "FORWARD", "LEFT", "RIGHT", "TOGGLE_LOAD")
UP, DOWN, LEFT_DIR, RIGHT_DIR = range(4)  # headings, as the original's Direction
# turning: the clockwise order of headings
_CLOCKWISE = (UP, RIGHT_DIR, DOWN, LEFT_DIR)
TURN_RIGHT = tuple(_CLOCKWISE[(_CLOCKWISE.index(d) + 1) % 4] for d in range(4))
TURN_LEFT = tuple(_CLOCKWISE[(_CLOCKWISE.index(d) - 1) % 4] for d in range(4))


class WarehouseGame:
    """One warehouse: ``reset(rng)`` spawns, ``step(actions, rng)`` applies the rules."""

    def __init__(self, config: RWAREConfig, layout: Layout) -> None:
        self.config = config
        self.layout = layout
        self.rows, self.cols = layout.rows, layout.cols
        self.n = config.n_agents
        self.highway = [h for row in layout.highway for h in row]
        self.goal_cells = [y * self.cols + x for x, y in layout.goals]
        self.home_cells = [y * self.cols + x for x, y in layout.shelf_cells]  # shelf id -> start cell
        self.n_shelves = len(self.home_cells)
        if self.n > self.rows * self.cols:
            raise ValueError(f"rware: n_agents={self.n} robots do not fit in a {self.rows}x{self.cols} warehouse")
        if config.queue_size >= self.n_shelves:
            raise ValueError(
                f"rware: request_queue_size {config.queue_size} must be below the {self.n_shelves} shelves, "
                "so that a delivered request can be replaced by an unrequested shelf"
            )
        # forward target of each (cell, heading), clamped to the grid as the original
        self.ahead = [[self._clamped(cell, d) for d in range(4)] for cell in range(self.rows * self.cols)]
        self.cell = [0] * self.n
        self.dir = [UP] * self.n
        self.carrying = [-1] * self.n  # shelf id or -1
        self.has_delivered = [False] * self.n
        self.message = [[0] * config.msg_bits for _ in range(self.n)]
        self.shelf_cell: list[int] = []
        self.agent_at: list[int] = []  # agent index + 1, or 0
        self.shelf_at: list[int] = []  # shelf id + 1, or 0
        self.requests: list[int] = []  # requested shelf ids, in queue order
        self.requested: list[bool] = []
        self.current_step = 0
        self.inactive_steps = 0
        self.last_tie = False

    def _clamped(self, cell: int, d: int) -> int:
        y, x = divmod(cell, self.cols)
        if d == UP:
            y = max(0, y - 1)
        elif d == DOWN:
            y = min(self.rows - 1, y + 1)
        elif d == LEFT_DIR:
            x = max(0, x - 1)
        else:
            x = min(self.cols - 1, x + 1)
        return y * self.cols + x

    # ------------------------------------------------------------------ reset
    def reset(self, rng: np.random.Generator) -> None:
        n, cells = self.n, self.rows * self.cols
        self.cell = rng.choice(cells, size=n, replace=False).tolist()
        self.dir = rng.choice(4, size=n).tolist()
        self.carrying = [-1] * n
        self.has_delivered = [False] * n
        self.message = [[0] * self.config.msg_bits for _ in range(n)]
        self.shelf_cell = list(self.home_cells)
        self.requests = rng.choice(self.n_shelves, size=self.config.queue_size, replace=False).tolist()
        self.requested = [False] * self.n_shelves
        for s in self.requests:
            self.requested[s] = True
        self.current_step = 0
        self.inactive_steps = 0
        self._recalc_grid()

    def _recalc_grid(self) -> None:
        cells = self.rows * self.cols
        self.shelf_at = shelf_at = [0] * cells
        for s, cell in enumerate(self.shelf_cell):
            shelf_at[cell] = s + 1
        self.agent_at = agent_at = [0] * cells
        for i, cell in enumerate(self.cell):
            agent_at[cell] = i + 1

    # ------------------------------------------------------------------- step
    def step(
        self, actions: list[int], rng: np.random.Generator, messages: list[list[int]] | None = None
    ) -> list[float]:
        """Apply one joint action (ints in 0..4) and return each agent's reward."""
        n = self.n
        if messages is not None:
            self.message = messages
        moving = self._resolve_moves(actions)
        rewards = [0.0] * n
        two_stage = self.config.reward_type == "two_stage"
        for i in range(n):
            a = actions[i]
            if a == FORWARD:
                if moving[i]:
                    self.cell[i] = target = self.ahead[self.cell[i]][self.dir[i]]
                    if self.carrying[i] >= 0:
                        self.shelf_cell[self.carrying[i]] = target
            elif a == LEFT:
                self.dir[i] = TURN_LEFT[self.dir[i]]
            elif a == RIGHT:
                self.dir[i] = TURN_RIGHT[self.dir[i]]
            elif a == TOGGLE_LOAD:
                cell = self.cell[i]
                if self.carrying[i] < 0:
                    shelf = self.shelf_at[cell]  # the grid of the previous state, as the original
                    if shelf:
                        self.carrying[i] = shelf - 1
                elif not self.highway[cell]:
                    self.carrying[i] = -1
                    if self.has_delivered[i] and two_stage:
                        rewards[i] += 0.5
                    self.has_delivered[i] = False
        self._recalc_grid()
        delivered = self._deliver(rewards, rng)
        self.inactive_steps = 0 if delivered else self.inactive_steps + 1
        self.current_step += 1
        return rewards

    def _resolve_moves(self, actions: list[int]) -> list[bool]:
        """Which FORWARD agents move, by the original's rules on the graph of moves.

        Each agent points from its cell to its target (its own cell unless it
        moves; a loaded agent heading for a standing shelf stays).  Every chain
        of agents ends at a staying agent (nobody moves into it), in a cycle (a
        cycle of 3 or more moves together; a head-on swap fails as a whole) or
        at an empty cell (the longest chain into it moves, the other branches
        wait).  Between equally long branches the original's networkx call picks
        the branch whose cell comes first in the node order of its subgraph copy,
        which :func:`networkx_node_rank` reproduces; ``self.last_tie`` records
        that such a choice was made.
        """
        n, cell, agent_at = self.n, self.cell, self.agent_at
        target = self._targets(actions)
        self.last_tie = False
        moving = [False] * n
        into: dict[int, list[int]] = {}  # cell -> movers heading there, by index
        for i in range(n):
            if target[i] != cell[i]:
                into.setdefault(target[i], []).append(i)
        if not into:
            return moving
        done = [False] * n
        for i in range(n):
            if done[i] or target[i] == cell[i]:
                continue
            path: list[int] = []
            position: dict[int, int] = {}
            j = i
            while True:
                if done[j]:  # joins a chain already resolved
                    break
                if j in position:  # a cycle
                    cycle = path[position[j] :]
                    if len(cycle) >= 3:
                        for k in cycle:
                            moving[k] = True
                    break
                position[j] = len(path)
                path.append(j)
                if target[j] == cell[j]:  # a staying agent blocks the chain
                    break
                ahead = agent_at[target[j]]
                if not ahead:  # the chain reaches an empty cell
                    for k in self._longest_chain(target[j], into, target):
                        moving[k] = True
                    break
                j = ahead - 1
            for k in path:
                done[k] = True
        return moving

    def _targets(self, actions: list[int]) -> list[int]:
        """Each agent's target cell (its own unless it moves forward and may try)."""
        cell, agent_at, shelf_at, carrying = self.cell, self.agent_at, self.shelf_at, self.carrying
        target = [0] * self.n
        for i in range(self.n):
            start = cell[i]
            t = self.ahead[start][self.dir[i]] if actions[i] == FORWARD else start
            if carrying[i] >= 0 and t != start and shelf_at[t]:
                other = agent_at[t]
                if not (other and carrying[other - 1] >= 0):
                    t = start  # a loaded robot cannot drive under a standing shelf
            target[i] = t
        return target

    def _longest_chain(self, sink: int, into: dict[int, list[int]], target: list[int]) -> list[int]:
        """The agents on the longest chain of moves that ends in the empty cell ``sink``."""
        cell = self.cell
        height: dict[int, int] = {}
        rank: dict[int, int] | None = None

        def chain_length(k: int) -> int:  # k and the agents queueing behind it
            if k not in height:
                height[k] = 1 + max((chain_length(q) for q in into.get(cell[k], ())), default=0)
            return height[k]

        chain = []
        c = sink
        while c in into:
            preds = into[c]
            lengths = [chain_length(k) for k in preds]
            best = max(lengths)
            tied = [k for k, length in zip(preds, lengths) if length == best]
            if len(tied) > 1:
                self.last_tie = True
                if rank is None:
                    rank = networkx_node_rank(cell, target, sink, self.cols)
                k = min(tied, key=lambda q: rank[cell[q]])
            else:
                k = tied[0]
            chain.append(k)
            c = cell[k]
        return chain

    def _deliver(self, rewards: list[float], rng: np.random.Generator) -> bool:
        delivered = False
        reward_type = self.config.reward_type
        for goal in self.goal_cells:
            shelf = self.shelf_at[goal] - 1
            if shelf < 0 or not self.requested[shelf]:
                continue
            delivered = True
            candidates = [s for s in range(self.n_shelves) if not self.requested[s]]
            new = candidates[int(rng.choice(len(candidates)))]
            self.requests[self.requests.index(shelf)] = new
            self.requested[shelf] = False
            self.requested[new] = True
            agent = self.agent_at[goal] - 1
            if reward_type == "global":
                for i in range(self.n):
                    rewards[i] += 1.0
            elif reward_type == "individual":
                rewards[agent] += 1.0
            else:
                self.has_delivered[agent] = True
                rewards[agent] += 0.5
        return delivered

    # ---------------------------------------------------------------- helpers
    def set_state(
        self,
        agents: list[tuple[int, int, int]],
        carrying: list[int | None] | None = None,
        shelves: dict[int, tuple[int, int]] | None = None,
        requests: list[int] | None = None,
    ) -> None:
        """Place agents as ``(x, y, heading)``; ``carrying[i]`` a shelf id or None;
        ``shelves`` moves shelves ``{id: (x, y)}``; ``requests`` sets the queue.

        For tests and hand-made situations.  A carried shelf is moved under its agent.
        """
        if len(agents) != self.n:
            raise ValueError(f"expected {self.n} agents as (x, y, heading), got {len(agents)}")
        cells = []
        for i, (x, y, d) in enumerate(agents):
            if not (0 <= x < self.cols and 0 <= y < self.rows) or d not in range(4):
                raise ValueError(
                    f"agent {i}: ({x}, {y}, {d}) is off the {self.cols}x{self.rows} floor or not a heading"
                )
            cells.append(y * self.cols + x)
        if len(set(cells)) != len(cells):
            raise ValueError("two agents share a cell")
        self.cell = cells
        self.dir = [d for _, _, d in agents]
        for s, (x, y) in (shelves or {}).items():
            self.shelf_cell[s] = y * self.cols + x
        self.carrying = [-1 if c is None else c for c in (carrying or [None] * self.n)]
        for i, s in enumerate(self.carrying):
            if s >= 0:
                self.shelf_cell[s] = self.cell[i]
        if len(set(self.shelf_cell)) != len(self.shelf_cell):
            raise ValueError("two shelves share a cell")
        if requests is not None:
            self.requests = list(requests)
            self.requested = [False] * self.n_shelves
            for s in self.requests:
                self.requested[s] = True
        self._recalc_grid()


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
