"""The next-action generator: hand-written gradients against torch autograd."""

import numpy as np
import torch

from learning.generator import ActionGenerator, GeneratorConfig


def test_uniform_before_training():
    gen = ActionGenerator(GeneratorConfig(), 100, 10, [1, 2])
    pattern = np.random.default_rng(0).dirichlet(np.ones(100), size=2)
    np.testing.assert_allclose(gen.probabilities(pattern), 0.5)


def autograd_step(gen: ActionGenerator, b: int, pattern, action: int, target: float, lr: float):
    """The same SGD step written the ordinary way: nn layers, BCE loss, backward."""
    l1 = torch.nn.Linear(pattern.shape[1], gen.net.w1.shape[2]).double()
    l2 = torch.nn.Linear(gen.net.w1.shape[2], gen.net.w2.shape[2]).double()
    with torch.no_grad():
        l1.weight.copy_(gen.net.w1[b].T)
        l1.bias.copy_(gen.net.b1[b])
        l2.weight.copy_(gen.net.w2[b].T)
        l2.bias.copy_(gen.net.b2[b])
    out = torch.sigmoid(l2(torch.tanh(l1(torch.from_numpy(pattern[b])))))
    loss = torch.nn.functional.binary_cross_entropy(out[action], torch.tensor(target, dtype=torch.float64))
    opt = torch.optim.SGD([*l1.parameters(), *l2.parameters()], lr=lr)
    opt.zero_grad()
    loss.backward()
    opt.step()
    return l1.weight.T.detach(), l1.bias.detach(), l2.weight.T.detach(), l2.bias.detach()


def test_hand_written_gradients_match_autograd():
    cfg = GeneratorConfig(hidden=7, lr=0.3)
    gen = ActionGenerator(cfg, 5, 4, [11, 12, 13])
    rng = np.random.default_rng(0)
    with torch.no_grad():  # leave the zero start so that every layer's gradient is exercised
        gen.net.w2.copy_(torch.from_numpy(rng.normal(size=gen.net.w2.shape)))
        gen.net.b2.copy_(torch.from_numpy(rng.normal(size=gen.net.b2.shape)))
    pattern = rng.dirichlet(np.ones(5), size=3)
    actions, targets = np.array([2, 0, 3]), np.array([1.0, 0.0, 1.0])
    rows = np.array([True, True, False])
    expected = [autograd_step(gen, b, pattern, int(actions[b]), float(targets[b]), cfg.lr) for b in range(2)]
    before = [t.clone() for t in (gen.net.w1[2], gen.net.b1[2], gen.net.w2[2], gen.net.b2[2])]
    hidden, probs = gen.forward(pattern)
    gen.train(pattern, hidden, probs, actions, targets, rows)
    for b in range(2):
        for got, want in zip((gen.net.w1[b], gen.net.b1[b], gen.net.w2[b], gen.net.b2[b]), expected[b], strict=True):
            torch.testing.assert_close(got, want, rtol=1e-10, atol=1e-12)
    for got, want in zip((gen.net.w1[2], gen.net.b1[2], gen.net.w2[2], gen.net.b2[2]), before, strict=True):
        assert torch.equal(got, want)  # a row outside ``rows`` is untouched


def test_training_moves_the_tried_output_towards_its_target():
    gen = ActionGenerator(GeneratorConfig(), 10, 3, [0])
    pattern = np.full((1, 10), 0.1)
    for target in (1.0, 0.0):
        for _ in range(50):
            h, p = gen.forward(pattern)
            gen.train(pattern, h, p, np.array([1]), np.array([target]), np.array([True]))
        p = gen.probabilities(pattern)[0]
        assert (p[1] > 0.9) if target else (p[1] < 0.1)


def test_frozen_generator_does_not_learn():
    gen = ActionGenerator(GeneratorConfig(), 10, 3, [0])
    gen.learning = False
    pattern = np.full((1, 10), 0.1)
    h, p = gen.forward(pattern)
    gen.train(pattern, h, p, np.array([1]), np.array([1.0]), np.array([True]))
    np.testing.assert_allclose(gen.probabilities(pattern), 0.5)
