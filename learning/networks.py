"""A batch of independent one-hidden-layer tanh MLPs (one per seed), with hand-written updates.

Every network of the model (next-action generator, actor, critic) is ``N - H (tanh) - O``.
Running all seeds as one batch of small matrices, with gradients written out by hand, is what
makes paper-scale runs fit on two cores; the tests check every update against torch autograd.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch

DTYPE = torch.float64


def init_layers(
    seed: int, sizes: tuple[int, int, int], zero_output: bool, dtype: torch.dtype = DTYPE
) -> list[torch.Tensor]:
    """``[W1 (N x H), b1, W2 (H x O), b2]`` drawn as ``torch.nn.Linear`` draws them (uniform in
    +-1/sqrt(fan_in)), from a generator seeded with ``seed``; the output layer zero if asked.
    The draws are made in float64 and then cast, so both precisions start from the same numbers."""
    n, h, o = sizes
    g = torch.Generator().manual_seed(int(seed))

    def uniform(shape, fan_in):
        bound = 1.0 / math.sqrt(fan_in)
        return (torch.rand(shape, generator=g, dtype=DTYPE) * 2 - 1) * bound

    w1, b1 = uniform((n, h), n), uniform((h,), n)
    if zero_output:
        w2, b2 = torch.zeros(h, o, dtype=DTYPE), torch.zeros(o, dtype=DTYPE)
    else:
        w2, b2 = uniform((h, o), h), uniform((o,), h)
    return [t.to(dtype) for t in (w1, b1, w2, b2)]


class BatchedMLP:
    """``B`` networks ``x -> tanh(x W1 + b1) -> (.) W2 + b2`` (the output is linear)."""

    def __init__(
        self, sizes: tuple[int, int, int], seeds: Sequence[int], zero_output: bool = False, dtype: torch.dtype = DTYPE
    ):
        self.sizes = sizes
        self.dtype = dtype
        layers = [init_layers(s, sizes, zero_output, dtype) for s in seeds]
        self.w1, self.b1, self.w2, self.b2 = (torch.stack([lay[i] for lay in layers]) for i in range(4))

    @property
    def batch_size(self) -> int:
        return self.w1.shape[0]

    def tensors(self) -> dict[str, torch.Tensor]:
        return {"w1": self.w1, "b1": self.b1, "w2": self.w2, "b2": self.b2}

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        for name, t in self.tensors().items():
            if arrays[name].shape != tuple(t.shape):
                raise ValueError(f"{name}: shape {arrays[name].shape}, expected {tuple(t.shape)}")
            t.copy_(torch.from_numpy(np.asarray(arrays[name])).to(self.dtype))

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Hidden activity and output for ``x`` of shape ``[B, N]`` or ``[B, K, N]``."""
        squeeze = x.dim() == 2
        x3 = x[:, None, :] if squeeze else x
        h = torch.tanh(torch.baddbmm(self.b1[:, None, :], x3, self.w1))
        out = torch.baddbmm(self.b2[:, None, :], h, self.w2)
        return (h[:, 0], out[:, 0]) if squeeze else (h, out)

    def ascend(self, x: torch.Tensor, h: torch.Tensor, d_out: torch.Tensor, lr: float) -> None:
        """One step ``theta += lr * d_out . d out / d theta`` for each network.

        ``x`` ``[B, N]`` and ``h`` ``[B, H]`` are the input and hidden activity of the forward
        pass; ``d_out`` ``[B, O]`` is the direction in output space (zero rows change nothing).
        """
        dz = torch.bmm(d_out[:, None, :], self.w2.transpose(1, 2))[:, 0] * (1.0 - h * h)  # before W2 moves
        self.w2.baddbmm_(h[:, :, None], d_out[:, None, :], alpha=lr)
        self.b2.add_(d_out, alpha=lr)
        self.w1.baddbmm_(x[:, :, None], dz[:, None, :], alpha=lr)
        self.b1.add_(dz, alpha=lr)
