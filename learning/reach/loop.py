"""A goal-oriented run from start to end: stage 1, the freeze, stage 2 (compiled where it can be)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from haptics.interface import World
from learning.explore import Progress
from learning.learners import MergeSOM
from learning.reach import compiled as engine
from learning.reach.config import ReachConfig
from learning.reach.stage1 import freeze, stage1_step
from learning.reach.stage2 import plan_step, stage2_step
from learning.reach.state import ReachResult, ReachState, new_state
from learning.seeding import streams


def run(
    state: ReachState,
    world: World,
    progress: Progress | None = None,
    checkpoint: Callable[[ReachState], None] | None = None,
    stop: Callable[[], bool] | None = None,
    compiled: bool | None = None,
) -> ReachResult:
    """Run ``state`` to the end; ``checkpoint(state)`` is offered a save after every step,
    and ``stop()`` true ends the run early (the state is then mid-run, ready to save).

    Stage 2 runs as the compiled loop of ``learning.reach.compiled`` where the world is a table
    and a C compiler exists (``compiled=None``), or as the batched torch step (``compiled=False``).
    """
    goal, cfg = world.goal(), state.config
    done_before = int(np.minimum(state.epoch, cfg.epochs).sum())
    while True:
        if not state.frozen:
            if (state.epoch < cfg.representation_epochs).any():
                stage1_step(state, world, goal)
            else:
                freeze(state)
                continue
        elif (state.epoch < cfg.epochs).any():
            if cfg.mode == "plan":
                plan_step(state, world, goal)
            elif compiled is not False and engine.usable(world) and isinstance(state.learner, MergeSOM):
                engine.run_stage2(state, world, goal, progress=progress, checkpoint=checkpoint, stop=stop)
                break
            else:
                if compiled:
                    raise RuntimeError(
                        "the compiled stage-2 loop cannot run here (not a table world, not the MSOM, or no compiler)"
                    )
                stage2_step(state, world, goal)
        else:
            break
        if progress is not None:
            done = int(np.minimum(state.epoch, cfg.epochs).sum())
            if done > done_before:
                progress(done - done_before)
                done_before = done
        if checkpoint is not None:
            checkpoint(state)
        if stop is not None and stop():
            break
    return ReachResult(state.seeds, cfg, state.history_attempts.copy(), state.history_reward.copy())


def reach(
    make_world: Callable[[list[np.random.Generator]], World],
    seeds: Sequence[int],
    config: ReachConfig,
    progress: Progress | None = None,
) -> ReachResult:
    """Goal-oriented learning with one hand per seed, from the RL start, to the end."""
    world = make_world([streams(int(s)).landmarks for s in seeds])
    world.reset("rl")
    return run(new_state(world, seeds, config), world, progress)
