"""The next-action generator: an MLP from the MSOM pattern to one probability per action.

A batch of independent networks (one per hand, ``learning.networks.BatchedMLP``) with a
hand-written update: each training signal is the binary cross-entropy of *one* output (the
action just tried) against 1 (it was allowed) or 0 (it was not), so the backward pass touches
one output column. The update is checked against torch autograd in the tests.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import torch

from learning.networks import BatchedMLP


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
    sampling proportional to the outputs is uniform (docs/model.md section 6).
    """

    def __init__(self, config: GeneratorConfig, pattern_size: int, n_actions: int, seeds: Sequence[int]):
        self.config = config
        self.learning = True
        self.net = BatchedMLP((pattern_size, config.hidden, n_actions), seeds, zero_output=True)

    @property
    def batch_size(self) -> int:
        return self.net.batch_size

    def forward(self, pattern: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """Hidden activity ``[B, H]`` and action probabilities ``[B, A]``."""
        h, logits = self.net.forward(torch.from_numpy(np.ascontiguousarray(pattern, dtype=np.float64)))
        return h, torch.sigmoid(logits)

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
        net = self.net
        delta = (probs[b, a] - y) * mask  # dBCE/dlogit of the tried output; 0 outside rows
        w2a = net.w2[b, :, a]  # [B, H], before its update
        dz1 = (delta[:, None] * w2a) * (1.0 - hidden * hidden)  # [B, H]
        net.w2[b, :, a] = w2a - (lr * delta)[:, None] * hidden
        net.b2[b, a] -= lr * delta
        net.w1.baddbmm_(p[:, :, None], dz1[:, None, :], alpha=-lr)
        net.b1.sub_(dz1, alpha=lr)
