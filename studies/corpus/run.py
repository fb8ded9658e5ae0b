"""The corpus run: each mesh in a child process of its own, stopped after a timeout, a row as it finishes.

``run_corpus`` fetches the chosen entries (or takes the meshes of a folder), times the box first,
and runs each mesh (``run_item``) in a child process of its own: a mesh that takes longer than
the timeout is stopped and recorded as such, and a crash of the child (a segfault in native
code) is a row too. The rows are printed as a markdown table as they finish, and written to
``OUT/corpus.md`` and ``OUT/corpus.json``. See docs/corpus.md.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path

from haptics.files import check_directory
from studies.corpus.catalogue import CORPUS, HELD_OUT, TUNED, BadCorpus, Entry, entries
from studies.corpus.item import BENCH_ACTIONS, BOX, Item, box_benchmark, run_item
from studies.corpus.table import HEADER, PART_TITLES, Row, _write, summary_lines, table_row
from studies.corpus.wheels import fetch, same_meshes

TIMEOUT = 900.0
"""Seconds one mesh may take (import and exploration) before it is stopped and recorded."""


def corpus_items(
    chosen: Sequence[Entry],
    cache: Path | None = None,
    find_links: Sequence[Path] = (),
    log: Callable[[str], None] = lambda msg: None,
    corpus: Sequence[Entry] = CORPUS,
) -> list[Item]:
    """The chosen entries fetched, as items to run (those that could not be fetched included).
    When held-out entries are chosen, the tuned part of ``corpus`` is fetched too, to flag the
    held-out entries whose meshes are a tuned entry's."""
    files = fetch(chosen, cache, find_links, log)
    held = {e.name: files[e.name] for e in chosen if e.part == HELD_OUT and isinstance(files[e.name], Path)}
    same: dict[str, str] = {}
    if held:
        tuned = [e for e in corpus if e.part == TUNED]
        got = {**files, **fetch([e for e in tuned if e.name not in files], cache, find_links, log)}
        paths = {e.name: got[e.name] for e in tuned if isinstance(got.get(e.name), Path)}
        if len(paths) < len(tuned):
            log(
                f"corpus: {len(tuned) - len(paths)} tuned entries could not be had; the same-mesh check leaves them out"
            )
        same = same_meshes(held, paths, corpus)
    items = []
    for e in chosen:
        got = files[e.name]
        source = e.source.short(e.member)
        common = dict(kind=e.kind, part=e.part, reference=e.reference, same_as=same.get(e.name, ""))
        if isinstance(got, Path):
            items.append(Item(e.name, source, got, **common))
        else:
            items.append(Item(e.name, source, None, problem=str(got), **common))
    return items


def folder_items(folder: Path) -> list[Item]:
    """Every mesh file (or model) in ``folder``, by name."""
    from haptics.objects.formats import SUFFIXES

    files = sorted(p for p in Path(folder).iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES)
    return [Item(p.stem, f"{folder.name}/{p.name}", p) for p in files]


def _forked(target: Callable, args: tuple, timeout: float):
    """``target(*args)`` in a forked child process of its own process group, its value sent
    back; a ``BadCorpus`` naming what stopped it (a timeout, a crash, an exception)."""
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)

    def run() -> None:
        os.setpgrp()
        try:
            send.send({"value": target(*args)})
        except BaseException as e:
            send.send({"error": f"{type(e).__name__}: {e}"})
        finally:
            send.close()

    sys.stdout.flush()
    sys.stderr.flush()
    child = context.Process(target=run, daemon=False)
    child.start()
    send.close()
    try:
        message = receive.recv() if receive.poll(timeout) else {"error": f"stopped after {timeout:.0f} s"}
    except EOFError:
        message = {"error": "the process died"}
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.pid, signal.SIGKILL)
        child.join()
        receive.close()
    if "error" in message:
        raise BadCorpus(message["error"])
    return message["value"]


def _child(conn, item: Item, steps: int, landmarks: int) -> None:
    os.setpgrp()  # a group of its own: whatever it starts is stopped with it
    try:
        row = run_item(item, steps, landmarks, _note, lambda name, r: conn.send({"stage": name, "row": r.as_dict()}))
        conn.send({"row": row.as_dict()})
    except BaseException as e:  # run_item records failures; this is a last resort
        conn.send({"error": f"ERROR {type(e).__name__}: {e}", "trace": traceback.format_exc()})
    finally:
        conn.close()


def run_isolated(item: Item, steps: int, landmarks: int, timeout: float) -> Row:
    """``run_item`` in a child process, stopped after ``timeout`` seconds; a crash of the child
    (a segfault in native code) is a row too."""
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(send, item, steps, landmarks), daemon=False)
    started = time.perf_counter()
    sys.stdout.flush()  # the child would write out a copy of what is buffered
    sys.stderr.flush()
    child.start()
    send.close()
    data, stage, last, ended = None, "starting", None, False
    try:
        while data is None and not ended:
            left = started + timeout - time.perf_counter()
            if left <= 0 or not receive.poll(left):
                break
            try:
                message = receive.recv()
            except EOFError:  # the child died without a word
                ended = True
                break
            if "stage" in message:
                stage, last = message["stage"], message["row"]
            else:
                data = message
        elapsed = time.perf_counter() - started
        if data is not None:
            child.join(5.0)  # it has said all it had to say: let it end on its own
    finally:  # on a timeout, and when this process is stopped (Ctrl-C, SIGTERM)
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(child.pid, signal.SIGKILL)
        child.join()
        receive.close()
    if last is not None:
        row = Row(**last)
    else:
        row = Row(item.name, item.source, item.kind, str(item.path or ""), item.part, item.same_as)
        row.reference = item.reference
    if data is None:
        if ended:
            why = f"ERROR crash: the process died while {stage} (exit code {child.exitcode})"
        else:
            why = f"timeout: stopped after {elapsed:.0f} s, {stage}"
        if stage == "exploring":  # the import's facts stand; the exploration did not end
            row.explore_status = why
        else:
            row.status, row.why = ("error" if ended else "timeout"), why.removeprefix("timeout: ")
        return row
    if "error" in data:
        row.status, row.why = "error", data["error"]
        return row
    return Row(**data["row"])


def _note(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def run_corpus(
    out: Path = Path("runs/corpus"),
    steps: int = 200,
    only: Sequence[str] = (),
    items: Sequence[Item] | None = None,
    find_links: Sequence[Path] = (),
    timeout: float | None = TIMEOUT,
    landmarks: int = 4,
    part: str = "all",
    printer: Callable[[str], None] = lambda line: print(line, flush=True),
    log: Callable[[str], None] = _note,
) -> list[Row]:
    """Run every mesh (``items``; default: the corpus, fetched, or the entries named in
    ``only``, of ``part``), print a markdown row per mesh as it finishes (a section per part),
    and write ``out/corpus.md`` and ``out/corpus.json``. ``timeout`` seconds per mesh (None:
    in this process, no limit). When there is an exploration, the box (``BOX``) is timed first,
    in a child process of its own as the meshes are."""
    out = check_directory(Path(out), "corpus output folder")
    out.mkdir(parents=True, exist_ok=True)
    if items is None:
        items = corpus_items(entries(only, part), find_links=find_links, log=log)
    else:
        items = [i for i in items if (not only or i.name in set(only)) and part in ("all", i.part)]
    box = None
    if steps > 0 and any(i.path is not None for i in items):
        actions = min(BENCH_ACTIONS, steps)
        try:
            box = (
                box_benchmark(actions, landmarks)
                if timeout is None
                else _forked(box_benchmark, (actions, landmarks), timeout)
            )
        except Exception as e:  # the comparison is lost, not the run
            box = {"object": BOX, "actions": actions, "error": f"{type(e).__name__}: {e}"}
        rate = box.get("actions_per_s")
        log(f"corpus: the box ({BOX}): " + (f"{rate:.0f} actions per CPU second" if rate else box.get("error", "")))
    rows: list[Row] = []
    started = time.perf_counter()
    for n, item in enumerate(items, 1):
        log(f"corpus [{n}/{len(items)}] {item.name} ({time.perf_counter() - started:.0f} s so far)")
        if timeout is None or item.path is None:
            row = run_item(item, steps, landmarks, log)
        else:
            row = run_isolated(item, steps, landmarks, timeout)
        if row.actions_per_s is not None and box and box.get("actions_per_s"):
            row.box_ratio = row.actions_per_s / box["actions_per_s"]
        if not rows or rows[-1].part != row.part:  # a section per part
            if rows:
                printer("")
            for line in (f"## {PART_TITLES.get(row.part, row.part)}", "", *HEADER):
                printer(line)
        rows.append(row)
        printer(table_row(row))
        _write(out, rows, steps, time.perf_counter() - started, complete=n == len(items), box=box)
    printer("")
    for line in summary_lines(rows):
        printer(line)
    return rows
