"""Stage 2 on a table world as one compiled loop per hand (``learning/reach/_stage2.c``).

The batched torch step (``learning.reach.stage2.stage2_step``) spends most of its time dispatching
some sixty small operations per attempt. On worlds that are transition tables (they offer
``World.automaton()``), the whole attempt (frozen MSOM, generator, policy, table step, TD
error, actor and critic steps) runs instead as C, one hand at a time, with that hand's
weights in cache; the C call releases the GIL, so hands run on all cores at once. The C code
is compiled on first use with the system's C compiler and kept in the cache folder; where
there is no compiler the torch path runs instead (same model, same results up to float
rounding order).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("_stage2.c")
FLAGS = ("-O3", "-march=native", "-fPIC", "-shared", "-std=c11")
LIBS = ("-lmvec", "-lm")
MODE_CODES = {"paper": 0, "paper-literal": 1, "improved": 2}
CACHE_ENV = "HAPTICS_CACHE"
ENGINE_ENV = "HAPTICS_ENGINE"
"""``torch`` forces the batched torch path even where the compiled one could run."""


class _Hands(ctypes.Structure):
    _fields_ = [
        *((name, ctypes.c_int64) for name in ("n", "h", "gh", "a", "m", "sb", "p1", "epochs", "block")),
        *((name, ctypes.c_int64) for name in ("states", "slots", "entries")),
        *((name, ctypes.c_int64) for name in ("mode", "max_attempts", "goal", "start")),
        ("gamma", ctypes.c_double),
        ("lr_actor", ctypes.c_float),
        ("lr_critic", ctypes.c_float),
        ("zeta", ctypes.c_double),
        ("nu", ctypes.c_double),
        *((name, ctypes.c_void_p) for name in ("next", "slip", "state_bits", "touched", "location", "bit")),
        *((f"{net}{part}", ctypes.c_void_p) for net in "acg" for part in ("w1", "b1", "w2", "b2")),
        *((name, ctypes.c_void_p) for name in ("msom_w", "msom_c", "merged", "pattern", "g", "start_g")),
        *((name, ctypes.c_void_p) for name in ("previous", "epoch", "attempts", "reward")),
        *((name, ctypes.c_void_p) for name in ("hist_attempts", "hist_reward", "world_state", "ubuf", "upos")),
        *((name, ctypes.c_void_p) for name in ("ckey", "cval", "cpattern", "cg", "cwinner", "ccount")),
    ]


_lock = threading.Lock()
_library: ctypes.CDLL | None = None
_failure: str | None = None


def _cache_dir() -> Path:
    """The cache folder as ``haptics.files.cache_dir`` finds it (the learner may not import it)."""
    root = os.environ.get(CACHE_ENV)
    if not root:
        root = str(Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "haptic-exploration")
    return Path(root) / "kernels"


def _cpu_signature() -> str:
    """What ``-march=native`` depends on: a compiled kernel is reused only on the same CPU kind."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
        return "\n".join(sorted({ln for ln in lines if ln.startswith(("model name", "flags"))}))
    except OSError:
        return platform.processor() or platform.machine()


def _compile() -> ctypes.CDLL:
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise RuntimeError("no C compiler (cc or gcc) on PATH")
    source = SOURCE.read_bytes()
    digest = hashlib.sha256(source + " ".join(FLAGS + LIBS).encode() + _cpu_signature().encode()).hexdigest()[:16]
    target = _cache_dir() / f"stage2-{digest}.so"
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            built = Path(tmp) / target.name
            done = subprocess.run(
                [compiler, *FLAGS, "-o", str(built), str(SOURCE), *LIBS], capture_output=True, text=True
            )
            if done.returncode != 0:
                raise RuntimeError(f"{compiler} failed on {SOURCE.name}: {done.stderr.strip()[:500]}")
            os.replace(built, target)  # atomic: a concurrent build never leaves half a library
    lib = ctypes.CDLL(str(target))
    lib.run_hand.restype = ctypes.c_int64
    lib.run_hand.argtypes = [ctypes.POINTER(_Hands), ctypes.c_int64, ctypes.c_int64]
    return lib


def library() -> ctypes.CDLL | None:
    """The compiled kernel, built on first use; None (with one warning) where it cannot be built."""
    global _library, _failure
    with _lock:
        if _library is None and _failure is None:
            try:
                _library = _compile()
            except (OSError, RuntimeError) as e:
                _failure = str(e)
                warnings.warn(f"the compiled stage-2 loop is unavailable ({e}); using torch", stacklevel=3)
        return _library


def usable(world) -> bool:
    """Whether stage 2 on ``world`` can run compiled: a table world, a kernel, not switched off."""
    if os.environ.get(ENGINE_ENV, "").lower() == "torch" or not hasattr(world, "automaton"):
        return False
    return library() is not None


def workers() -> int:
    """Hands run at once: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def _ptr(a: np.ndarray | None) -> int | None:
    return None if a is None else a.ctypes.data


def _contiguous(a: np.ndarray, dtype) -> np.ndarray:
    if a.dtype != dtype or not a.flags.c_contiguous:
        raise ValueError(f"the compiled loop needs C-contiguous {np.dtype(dtype).name} arrays, got {a.dtype}")
    return a


CHUNK_EPOCHS = 200
"""Epochs a hand runs per call between rounds of progress, checkpoint offers and stop checks."""
CACHE_ENTRIES = 1024
"""Entries of each hand's cache of frozen-MSOM answers (a cube run uses about 130)."""


def _hands(state, auto, goal: int) -> tuple[_Hands, list[np.ndarray]]:
    """The C view of ``state`` and the world's arrays (and the arrays it points into, kept alive)."""
    cfg = state.config
    lr_actor, lr_critic = cfg.learning_rates
    msom, cache = state.learner, state.cache
    f32, f64, i64 = np.float32, np.float64, np.int64
    nets = {"a": state.actor, "c": state.critic, "g": state.generator32}
    arrays = {f"{k}{p}": _contiguous(t.numpy(), f32) for k, net in nets.items() for p, t in net.tensors().items()}
    arrays |= {
        "next": auto.next,
        "slip": auto.slip,
        "state_bits": auto.state_bits,
        "touched": auto.touched,
        "location": auto.location,
        "bit": auto.bit,
        "msom_w": _contiguous(msom.w, f64),
        "msom_c": _contiguous(msom.c, f64),
        "merged": _contiguous(cache.merged, f64),
        "pattern": _contiguous(state.pattern, f64),
        "g": _contiguous(state.g, f32),
        "start_g": _contiguous(state.start_g, f32),
        "previous": _contiguous(cache.previous, i64),
        "epoch": _contiguous(state.epoch, i64),
        "attempts": _contiguous(state.attempts, i64),
        "reward": _contiguous(state.reward, i64),
        "hist_attempts": _contiguous(state.history_attempts, np.int32),
        "hist_reward": _contiguous(state.history_reward, np.int32),
        "world_state": _contiguous(auto.state, i64),
        "ubuf": _contiguous(state.uniforms.buffer, f64),
        "upos": _contiguous(state.uniforms.position, i64),
    }
    n, h, a = state.actor.sizes
    batch, entries, slots = len(state.seeds), CACHE_ENTRIES, 4 * CACHE_ENTRIES
    arrays |= {
        "ckey": np.zeros((batch, slots), i64),
        "cval": np.zeros((batch, slots), i64),
        "cpattern": np.zeros((batch, entries, n), f32),
        "cg": np.zeros((batch, entries, a), f32),
        "cwinner": np.zeros((batch, entries), i64),
        "ccount": np.zeros(batch, i64),
    }
    hands = _Hands(
        states=auto.next.shape[0],
        slots=slots,
        entries=entries,
        n=n,
        h=h,
        gh=nets["g"].sizes[1],
        a=a,
        m=msom.w.shape[2],
        sb=auto.state_bits.shape[1],
        p1=auto.bit.shape[1],
        epochs=cfg.epochs,
        block=state.uniforms.buffer.shape[1],
        mode=MODE_CODES[cfg.mode],
        max_attempts=cfg.max_attempts,
        goal=goal,
        start=auto.start,
        gamma=cfg.gamma,
        lr_actor=lr_actor,
        lr_critic=lr_critic,
        zeta=msom.config.zeta,
        nu=msom.config.nu,
        **{name: _ptr(arr) for name, arr in arrays.items()},
    )
    return hands, [a for a in arrays.values() if a is not None]


def run_stage2(
    state,
    world,
    goal: int,
    chunk: int | None = None,
    progress: Callable[[int], None] | None = None,
    checkpoint: Callable | None = None,
    stop: Callable[[], bool] | None = None,
) -> None:
    """Run every hand's stage 2 to the end (or until ``stop()``), ``chunk`` epochs a hand at a time
    (default ``CHUNK_EPOCHS``).

    Between rounds (every hand advanced by up to ``chunk`` epochs) the progress is reported,
    a checkpoint offered and ``stop`` asked; the state is then whole, as after a torch step.
    """
    lib = library()
    cfg = state.config
    chunk = CHUNK_EPOCHS if chunk is None else chunk
    auto = world.automaton()
    hands, keep = _hands(state, auto, goal)
    pointer = ctypes.byref(hands)

    def advance(b: int, until: int) -> None:
        while (status := lib.run_hand(pointer, b, until)) == 1:  # the hand's uniforms ran out
            state.uniforms.refill(b)
        if status < 0:
            raise ValueError("the network or input sizes exceed the compiled loop's limits")

    with ThreadPoolExecutor(max_workers=workers()) as pool:
        while (state.epoch < cfg.epochs).any():
            before = int(np.minimum(state.epoch, cfg.epochs).sum())
            rows = np.flatnonzero(state.epoch < cfg.epochs)
            targets = np.minimum(state.epoch[rows] + chunk, cfg.epochs)
            list(pool.map(advance, rows.tolist(), targets.tolist()))
            if progress is not None:
                progress(int(np.minimum(state.epoch, cfg.epochs).sum()) - before)
            if checkpoint is not None:
                checkpoint(state)
            if stop is not None and stop():
                break
    del keep
