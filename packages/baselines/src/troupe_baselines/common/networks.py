"""Agent networks (MLP or GRU, shared or one per agent) and critics; the agent ids shared networks see."""

from __future__ import annotations

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F


def with_agent_ids(x: th.Tensor, agent_ids: th.Tensor) -> th.Tensor:
    """``x [..., N, D]`` with each agent's one-hot id (a row of ``agent_ids [N, N]``) appended: ``[..., N, D + N]``."""
    return th.cat([x, agent_ids.expand(*x.shape[:-2], -1, -1)], dim=-1)


class AgentNetwork(nn.Module):
    """``obs -> Q-values`` for every agent: ``fc -> ReLU -> (GRU | fc -> ReLU) -> fc``.

    With ``share_parameters`` one network serves all agents, which then see a
    one-hot agent id (``add_agent_id``); otherwise each agent has its own.
    Inputs are ``[batch, n_agents, obs_dim]``; the hidden state
    ``[batch, n_agents, hidden_dim]``.
    """

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        n_agents: int,
        hidden_dim: int = 64,
        use_rnn: bool = False,
        share_parameters: bool = True,
        add_agent_id: bool = True,
    ) -> None:
        super().__init__()
        self.n_agents, self.hidden_dim, self.use_rnn = n_agents, hidden_dim, use_rnn
        self.share_parameters = share_parameters
        self.add_agent_id = add_agent_id and share_parameters
        in_dim = obs_dim + (n_agents if self.add_agent_id else 0)
        copies = 1 if share_parameters else n_agents
        self.fc1 = nn.ModuleList(nn.Linear(in_dim, hidden_dim) for _ in range(copies))
        self.core = nn.ModuleList(
            (nn.GRU(hidden_dim, hidden_dim) if use_rnn else nn.Linear(hidden_dim, hidden_dim)) for _ in range(copies)
        )
        self.fc2 = nn.ModuleList(nn.Linear(hidden_dim, n_actions) for _ in range(copies))
        self.register_buffer("agent_ids", th.eye(n_agents), persistent=False)
        self._after_stacking()

    n_seeds = 1  # S > 1: the stacked networks of a seed group (see `troupe_baselines.common.stacking`)

    def _after_stacking(self) -> None:
        """Forget the numpy views of the parameters for `act` (keyed by where their memory is; see `_numpy_weights`)."""
        self._numpy_params = list(self.parameters())
        self._numpy_key: list[int] | None = None
        self._numpy_cache: list[list[np.ndarray]] = []

    def initial_state(self, batch: int) -> th.Tensor:
        return th.zeros(batch, self.n_agents, self.hidden_dim, device=self.agent_ids.device)

    def forward(self, obs: th.Tensor, hidden: th.Tensor | None = None) -> tuple[th.Tensor, th.Tensor]:
        batch = obs.shape[0]
        if hidden is None:
            hidden = self.initial_state(batch)
        if self.add_agent_id:
            obs = with_agent_ids(obs, self.agent_ids)
        if self.share_parameters:
            q, h = self._one(0, obs.reshape(batch * self.n_agents, -1), hidden.reshape(batch * self.n_agents, -1))
            return q.view(batch, self.n_agents, -1), h.view(batch, self.n_agents, -1)
        outs = [self._one(i, obs[:, i], hidden[:, i]) for i in range(self.n_agents)]
        return th.stack([q for q, _ in outs], dim=1), th.stack([h for _, h in outs], dim=1)

    def _one(self, k: int, x: th.Tensor, h: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        x = F.relu(self.fc1[k](x))
        if self.use_rnn:
            _, h = self.core[k](x.unsqueeze(0), h.unsqueeze(0).contiguous())
            h = h.squeeze(0)
        else:
            h = F.relu(self.core[k](x))
        return self.fc2[k](h), h

    def act(self, obs: np.ndarray, hidden: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`forward` for acting, as numpy arrays (``[batch, n_agents, ...]``), without autograd.

        On CPU the same maths runs in numpy on the parameters' memory: for the
        few rows of a collection step this costs a fraction of a torch call
        (whose GRU sets up its kernels every time).  Elsewhere it calls :meth:`forward`.
        """
        if self.agent_ids.device.type != "cpu":
            with th.no_grad():
                h = None if hidden is None else th.as_tensor(hidden, device=self.agent_ids.device)
                out, h = self(th.as_tensor(obs, device=self.agent_ids.device), h)
            return out.cpu().numpy(), h.cpu().numpy()
        batch = obs.shape[0]
        if hidden is None:
            hidden = np.zeros((batch, self.n_agents, self.hidden_dim), np.float32)
        weights = self._numpy_weights()
        if self.n_seeds > 1:
            return self._act_stacked(weights, obs, hidden)
        if self.share_parameters:
            w1, b1 = weights[0][:2]
            rows = batch * self.n_agents
            x = obs.reshape(rows, -1) @ w1[: obs.shape[-1]]
            if self.add_agent_id:  # the one-hot id's share of the first layer: one weight row per agent
                b1 = w1[obs.shape[-1] :] + b1
            x = x.reshape(batch, self.n_agents, -1)
            x += b1
            out, h = self._act_rest(weights[0], x.reshape(rows, -1), hidden.reshape(rows, -1))
            return out.reshape(batch, self.n_agents, -1), h.reshape(batch, self.n_agents, -1)
        outs = [self._act_rest(w, obs[:, i] @ w[0] + w[1], hidden[:, i]) for i, w in enumerate(weights)]
        return np.stack([o for o, _ in outs], axis=1), np.stack([h for _, h in outs], axis=1)

    def _numpy_weights(self) -> list[list[np.ndarray]]:
        """Each copy's parameters as numpy views of their memory (transposed weights), rebuilt if it moved.

        The optimiser and ``load_state_dict`` write into the same memory, so
        the views stay current; ``.to()`` and the like allocate anew, which
        the data pointers show.
        """
        key = [p.data_ptr() for p in self._numpy_params]
        if self._numpy_key != key:
            self._numpy_cache = []
            for k in range(len(self.fc1)):
                layers = [self.fc1[k], self.core[k], self.fc2[k]]
                if self.use_rnn:
                    gru = self.core[k]
                    layers[1:2] = [(gru.weight_ih_l0, gru.bias_ih_l0), (gru.weight_hh_l0, gru.bias_hh_l0)]
                pairs = [m if isinstance(m, tuple) else (m.weight, m.bias) for m in layers]
                if self.n_seeds > 1:  # [S, in, out] weights, [S, 1, out] biases
                    arrays = [(w.detach().numpy().swapaxes(1, 2), b.detach().numpy()[:, None]) for w, b in pairs]
                else:
                    arrays = [(w.detach().numpy().T, b.detach().numpy()) for w, b in pairs]
                self._numpy_cache.append([a for pair in arrays for a in pair])
            self._numpy_key = key
        return self._numpy_cache

    def _act_stacked(
        self, weights: list[list[np.ndarray]], obs: np.ndarray, hidden: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`act` for a seed group: rows ``[S * E, ...]`` seed-major, each block by its run's weights."""
        S, N, H = self.n_seeds, self.n_agents, self.hidden_dim
        E, D = obs.shape[0] // S, obs.shape[-1]
        if self.share_parameters:
            w1, b1 = weights[0][:2]
            x = obs.reshape(S, E * N, D) @ w1[:, :D]
            if self.add_agent_id:
                b1 = (w1[:, D:] + b1)[:, None]  # [S, 1, N, H]: each agent's id row and the bias
            x = x.reshape(S, E, N, -1)
            x += b1
            out, h = self._act_rest(weights[0], x.reshape(S, E * N, -1), hidden.reshape(S, E * N, H))
            return out.reshape(S * E, N, -1), h.reshape(S * E, N, H)
        outs = [
            self._act_rest(w, obs[:, i].reshape(S, E, D) @ w[0] + w[1], hidden[:, i].reshape(S, E, H))
            for i, w in enumerate(weights)
        ]
        return (
            np.stack([o.reshape(S * E, -1) for o, _ in outs], axis=1),
            np.stack([h.reshape(S * E, H) for _, h in outs], axis=1),
        )

    def _act_rest(self, weights: list[np.ndarray], x: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Everything after the first layer's affine map ``x``: ReLU, core, output layer."""
        np.maximum(x, 0.0, out=x)
        if self.use_rnn:
            w_ih, b_ih, w_hh, b_hh, w_out, b_out = weights[2:]
            H = self.hidden_dim
            gi = x @ w_ih
            gi += b_ih
            gh = h @ w_hh
            gh += b_hh
            rz = gi[..., : 2 * H] + gh[..., : 2 * H]
            rz = 1.0 / (1.0 + np.exp(-rz))
            n = gh[..., 2 * H :] * rz[..., :H]
            n += gi[..., 2 * H :]
            np.tanh(n, out=n)
            h = (n + rz[..., H:] * (h - n)).astype(np.float32, copy=False)
        else:
            w_core, b_core, w_out, b_out = weights[2:]
            h = x @ w_core
            h += b_core
            np.maximum(h, 0.0, out=h)
        out = h @ w_out
        out += b_out
        return out, h

    def forward_sequence(self, obs: th.Tensor, hidden: th.Tensor | None = None) -> th.Tensor:
        """Outputs for sequences ``[batch, time, n_agents, obs_dim]`` from ``hidden [batch, n_agents, H]``.

        The state defaults to zeros (whole episodes); an MLP ignores it.  The
        recurrent core runs over the time axis in one call (no Python loop).
        """
        if self.add_agent_id:
            obs = with_agent_ids(obs, self.agent_ids)
        if self.share_parameters:
            return self._sequence(0, obs, hidden)
        return th.stack(
            [
                self._sequence(i, obs[:, :, i : i + 1], None if hidden is None else hidden[:, i : i + 1])[:, :, 0]
                for i in range(self.n_agents)
            ],
            dim=2,
        )

    def _sequence(self, k: int, obs: th.Tensor, hidden: th.Tensor | None) -> th.Tensor:
        batch, steps, agents = obs.shape[:3]
        if not self.use_rnn:
            return self.fc2[k](F.relu(self.core[k](F.relu(self.fc1[k](obs)))))
        h0 = None if hidden is None else hidden.reshape(1, batch * agents, -1).contiguous()
        if self.n_seeds > 1:  # stacked layers take the seed-major batch first; only the GRU runs time-major
            x = F.relu(self.fc1[k](obs)).transpose(0, 1).reshape(steps, batch * agents, -1)
            out, _ = self.core[k](x, h0)
            return self.fc2[k](out.view(steps, batch, agents, -1).transpose(0, 1))
        # time-major from the start: the (narrow) observations are reordered, not the wide hidden layers
        x = F.relu(self.fc1[k](obs.transpose(0, 1).reshape(steps, batch * agents, -1)))
        out, _ = self.core[k](x, h0)
        return self.fc2[k](out).view(steps, batch, agents, -1).transpose(0, 1)


class CriticNetwork(nn.Module):
    """A three-layer ReLU MLP per agent: ``[..., n_agents, in_dim] -> [..., n_agents, out_dim]``.

    With ``share_parameters`` one network serves every agent (its inputs then
    carry the agent id); otherwise each agent has its own.
    """

    def __init__(
        self, in_dim: int, out_dim: int, n_agents: int, hidden_dim: int = 128, share_parameters: bool = True
    ) -> None:
        super().__init__()
        self.n_agents, self.share_parameters = n_agents, share_parameters
        copies = 1 if share_parameters else n_agents
        self.nets = nn.ModuleList(
            nn.Sequential(
                nn.Linear(in_dim, hidden_dim),
                nn.ReLU(),
                nn.Linear(hidden_dim, hidden_dim),
                nn.ReLU(),
                nn.Linear(hidden_dim, out_dim),
            )
            for _ in range(copies)
        )

    def forward(self, inputs: th.Tensor) -> th.Tensor:
        if self.share_parameters:
            return self.nets[0](inputs)
        return th.stack([net(inputs[..., i, :]) for i, net in enumerate(self.nets)], dim=-2)
