"""The best the `paper-literal` policy can do: perfect networks, the printed formula.

With a perfect actor (softmax(z) one-hot on a shortest-path action) and a perfect generator
(g = 1 for allowed actions, 0 for refused ones), softmax(softmax(z) * g) still gives the best
action only e / (e + 9) of the probability. This walks that policy on the reference world
and prints the median attempts per epoch it reaches, beside the optimum and the `paper`
(logit) reading with the same perfect networks. Usage:
    python scripts/literal_ceiling.py [--object cube] [--epochs 20000] [--logit 10]
"""

from __future__ import annotations

import argparse
from collections import deque

import numpy as np

from haptics.objects import parse_object
from haptics.rules import REFUSED, ArticulatedRules, compile_rules


def distances_to_goal(table) -> np.ndarray:
    """BFS distance (in allowed actions) from every state to a state at the goal."""
    n = table.n_states
    back = [[] for _ in range(n)]
    for s in range(n):
        for t in table.next[s]:
            if t != REFUSED:
                back[t].append(s)
    dist = np.full(n, np.inf)
    queue = deque(int(s) for s in np.flatnonzero(table.location == table.goal))
    for s in queue:
        dist[s] = 0
    while queue:
        t = queue.popleft()
        for s in back[t]:
            if dist[s] == np.inf:
                dist[s] = dist[t] + 1
                queue.append(s)
    return dist


def median_attempts(table, probs_of, epochs: int, cap: int, rng: np.random.Generator) -> float:
    out = []
    for _ in range(epochs):
        s, attempts = table.start, 0
        while table.location[s] != table.goal and attempts < cap:
            a = rng.choice(len(table.actions), p=probs_of(s))
            attempts += 1
            t = table.next[s, a]
            s = s if t == REFUSED else int(t)
        out.append(attempts)
    return float(np.median(out))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="cube")
    parser.add_argument("--epochs", type=int, default=20_000)
    parser.add_argument("--logit", type=float, default=10.0, help="the perfect actor's logit for the best action")
    args = parser.parse_args()
    table = compile_rules(ArticulatedRules(parse_object(args.object)))
    dist = distances_to_goal(table)
    n_a = len(table.actions)

    def best(s: int) -> int:
        nxt = [dist[t] if t != REFUSED else np.inf for t in table.next[s]]
        return int(np.argmin(nxt))

    def softmax(v):
        e = np.exp(v - v.max())
        return e / e.sum()

    def perfect(s):
        z = np.zeros(n_a)
        z[best(s)] = args.logit
        g = (table.next[s] != REFUSED).astype(float)
        return z, g

    rng = np.random.default_rng(0)
    literal = median_attempts(table, lambda s: softmax(softmax(perfect(s)[0]) * perfect(s)[1]), args.epochs, 100, rng)
    logit = median_attempts(table, lambda s: softmax(perfect(s)[0] * perfect(s)[1]), args.epochs, 100, rng)
    print(f"{table.n_states} states; optimum {int(dist[table.start])} actions from the RL start")
    print(f"perfect networks, paper-literal softmax(softmax(z) * g): median {literal:.1f} attempts per epoch")
    print(f"perfect networks, paper (logit)  softmax(z * g), z = {args.logit:g}: median {logit:.1f} attempts per epoch")
    print(f"the literal reading gives the best action at most e / (e + 9) = {np.e / (np.e + 9):.3f} of the probability")


if __name__ == "__main__":
    main()
