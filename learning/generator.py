"""The next-action generator: an MLP from the MSOM pattern to one probability per action.

A batch of independent networks (one per hand) with hand-written gradients: each training
signal is the binary cross-entropy of *one* output (the action just tried) against 1 (it was
allowed) or 0 (it was not), so the backward pass touches one output column. The gradients
are checked against torch autograd in the tests.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import torch


@dataclasses.dataclass(frozen=True)
class GeneratorConfig:
    """Shape and training of the generator (the paper: 100-100-A, sigmoid outputs)."""

    hidden: int = 100
    """Hidden units (one tanh layer)."""
    lr: float = 0.5
    """Plain SGD step size per training signal."""

    def __post_init__(self) -> None:
        if self.hidden < 1 or not self.lr > 0:
            raise ValueError(f"GeneratorConfig: need hidden >= 1 and lr > 0, got {self}")


class ActionGenerator:
    """A batch of MLPs ``pattern -> tanh(W1 p + b1) -> sigmoid(W2 h + b2)``.

    The output layer starts at zero, so every action has probability 0.5 before training and
    sampling proportional to the outputs is uniform, as MODEL.md asks.
    """

    def __init__(self, config: GeneratorConfig, pattern_size: int, n_actions: int, seeds: Sequence[int]):
        self.config = config
        self.learning = True
        bound = 1.0 / math.sqrt(pattern_size)  # torch.nn.Linear's default init range
        w1, b1 = [], []
        for seed in seeds:
            g = torch.Generator().manual_seed(int(seed))
            w1.append((torch.rand(pattern_size, config.hidden, generator=g, dtype=torch.float64) * 2 - 1) * bound)
            b1.append((torch.rand(config.hidden, generator=g, dtype=torch.float64) * 2 - 1) * bound)
        self.w1 = torch.stack(w1)  # [B, N, H]
        self.b1 = torch.stack(b1)  # [B, H]
        self.w2 = torch.zeros(len(seeds), config.hidden, n_actions, dtype=torch.float64)  # [B, H, A]
        self.b2 = torch.zeros(len(seeds), n_actions, dtype=torch.float64)  # [B, A]

    @property
    def batch_size(self) -> int:
        return self.w1.shape[0]

    def forward(self, pattern: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """Hidden activity ``[B, H]`` and action probabilities ``[B, A]``."""
        p = torch.from_numpy(np.ascontiguousarray(pattern, dtype=np.float64))
        h = torch.tanh(torch.baddbmm(self.b1[:, None, :], p[:, None, :], self.w1)[:, 0])
        g = torch.sigmoid(torch.baddbmm(self.b2[:, None, :], h[:, None, :], self.w2)[:, 0])
        return h, g

    def probabilities(self, pattern: np.ndarray) -> np.ndarray:
        return self.forward(pattern)[1].numpy()

    def train(
        self,
        pattern: np.ndarray,
        hidden: torch.Tensor,
        probs: torch.Tensor,
        actions: np.ndarray,
        targets: np.ndarray,
        rows: np.ndarray,
    ) -> None:
        """One SGD step on BCE(probs[b, actions[b]], targets[b]) for each ``b`` in ``rows``.

        ``hidden`` and ``probs`` must come from ``forward(pattern)`` with the current weights.
        """
        if not self.learning or not np.any(rows):
            return
        b = torch.arange(self.batch_size)
        a = torch.from_numpy(np.asarray(actions, dtype=np.int64))
        y = torch.from_numpy(np.asarray(targets, dtype=np.float64))
        mask = torch.from_numpy(np.asarray(rows, dtype=np.float64))
        p = torch.from_numpy(np.ascontiguousarray(pattern, dtype=np.float64))
        lr = self.config.lr
        delta = (probs[b, a] - y) * mask  # dBCE/dlogit of the tried output; 0 outside rows
        w2a = self.w2[b, :, a]  # [B, H], before its update
        dz1 = (delta[:, None] * w2a) * (1.0 - hidden * hidden)  # [B, H]
        self.w2[b, :, a] = w2a - (lr * delta)[:, None] * hidden
        self.b2[b, a] -= lr * delta
        self.w1.baddbmm_(p[:, :, None], dz1[:, None, :], alpha=-lr)
        self.b1.sub_(dz1, alpha=lr)
