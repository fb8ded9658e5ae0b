"""The reproduction sweep: the same table through the local pool and a local Ray instance,
resuming after a kill, retrying a crashed run once, and the claims table."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from studies.reproduce import FULL, QUICK, Scale, claims, plan, reproduce
from studies.sweep import Run, run_sweep

ROOT = Path(__file__).resolve().parents[2]
TINY = Scale(seeds=2, steps=150, heldout=50, epochs=8, reach_landmarks=(0,), representation_epochs=3)
TINY_EXPLORE = {"explore-cube-articulated-k0", "explore-cube-articulated-k4", "explore-cube-unarticulated-k0"}


def tiny_runs() -> list[Run]:
    """The real plan at a tiny scale, on the reference world (no physics table to compile)."""
    runs = []
    for r in plan(TINY):
        if r.params["kind"] == "explore" and r.name not in TINY_EXPLORE:
            continue
        params = dict(r.params, world="reference")
        runs.append(Run(r.name, params, r.cost))
    return runs


def table(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def test_the_plan_covers_every_figure():
    names = [r.name for r in plan(FULL)]
    assert len(names) == len(set(names)) == 12 + 8
    assert "explore-cuboid-unarticulated-k4" in names and "reach-cube-paper-k24" in names
    assert all(r.params["seeds"] == list(range(30)) for r in plan(FULL))
    assert {r.params["world"] for r in plan(QUICK) if r.params["hand"] == "articulated"} == {"table"}


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The tiny sweep run once in the local pool: ``(folder, report, sweep)``."""
    folder = tmp_path_factory.mktemp("local")
    report, sweep = reproduce(folder, TINY, "local", 2, log=lambda m: None, runs=tiny_runs())
    return folder, report, sweep


SWEEP = pytest.mark.xdist_group("tiny-sweep")
"""The tests that read the ``local`` sweep, in one worker (``pytest -n`` with ``--dist loadgroup``, as
``make test`` runs them): it is run once, not once per worker."""


@SWEEP
def test_local_pool_and_local_ray_give_the_same_table(tmp_path, local):
    folder, report, sweep = local
    _, ray = reproduce(tmp_path / "ray", TINY, "ray-local", 2, log=lambda m: None, runs=tiny_runs())
    assert not sweep.failed and not ray.failed
    assert table(folder / "results.csv") == table(tmp_path / "ray" / "results.csv")
    text = report.read_text()
    assert "| C1 P_max on the bare cube beats chance |" in text and "| C6 " in text
    assert (folder / "figures_3_4.png").exists() and (folder / "figure_7.png").exists()


@SWEEP
def test_a_killed_sweep_resumes_and_ends_with_the_same_table(tmp_path, local):
    runs = tiny_runs()
    folder, _, whole = local
    out = tmp_path / "killed"
    script = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r}); sys.path.insert(0, {str(ROOT / 'tests' / 'studies')!r})\n"
        "from test_reproduce import tiny_runs, TINY\n"
        "from studies.reproduce import reproduce\n"
        f"reproduce({str(out)!r}, TINY, 'local', 1, runs=tiny_runs())\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True, env={**os.environ})
    deadline = time.monotonic() + 600  # generous: a loaded machine is slow to spawn workers
    while time.monotonic() < deadline and len(list((out / "runs").glob("*.json"))) < 2 and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its workers, mid-run
    proc.wait()
    done = len(list((out / "runs").glob("*.json")))
    assert 2 <= done < len(runs)
    _, resumed = reproduce(out, TINY, "local", 1, log=lambda m: None, runs=runs)
    assert len(resumed.resumed) == done and not resumed.failed
    assert table(out / "results.csv") == table(folder / "results.csv")
    assert whole.results.keys() == resumed.results.keys()


def flaky(params: dict) -> dict:
    """Fails the first time it sees a marker-less folder, or always when asked to."""
    if params.get("always"):
        raise RuntimeError("this run always fails")
    marker = Path(params["marker"])
    if params.get("once") and not marker.exists():
        marker.write_text("failed once")
        raise RuntimeError("a transient failure")
    return {"value": params["value"] * 2}


def test_a_crashed_run_is_retried_once_and_does_not_take_the_others_down(tmp_path):
    marker = str(tmp_path / "marker")
    runs = [
        Run("ok", {"value": 1, "marker": marker}),
        Run("transient", {"value": 2, "marker": marker, "once": True}),
        Run("broken", {"value": 3, "marker": marker, "always": True}),
    ]
    messages = []
    result = run_sweep(runs, flaky, tmp_path / "runs", "local", 2, log=messages.append)
    assert result.results["ok"] == {"value": 2} and result.results["transient"] == {"value": 4}
    assert list(result.failed) == ["broken"] and "always fails" in result.failed["broken"]
    assert any("trying it again" in m for m in messages) and any("going on without it" in m for m in messages)
    assert not (tmp_path / "runs" / "broken.json").exists()


def test_claims_on_hand_made_results():
    """A cube that beats chance clearly, and one that does not."""

    def summary(per_seed, chance=1 / 24):
        from studies.summaries import mean_ci95

        return {
            "held_out": {
                "p_max": mean_ci95(per_seed),
                "d_geodesic": mean_ci95([2.4] * len(per_seed)),
                "ceiling": {"p_max": mean_ci95([0.09] * len(per_seed))},
            },
            "chance": {"p_max": chance, "d_geodesic": 2.5},
            "config": {"landmarks": 0},
        }

    good = claims({"explore-cube-articulated-k0": summary([0.10, 0.11, 0.12, 0.10])})
    bad = claims({"explore-cube-articulated-k0": summary([0.040, 0.043, 0.041, 0.044])})
    assert good[0]["claim"].startswith("C1") and good[0]["holds"]
    assert not bad[0]["holds"] and "symmetry" in bad[0]["why"]


@pytest.mark.slow
def test_the_quick_reproduction_runs(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "studies.cli", "reproduce", "--quick", "--out", str(tmp_path), "--quiet"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "REPORT.md").exists()


def test_reproduce_plans_the_learner_apart():
    msom, hopfield = plan(QUICK), plan(QUICK, "hopfield")
    assert len(msom) == len(hopfield)
    assert all(r.name.endswith("-hopfield") and r.params["learner"] == "hopfield" for r in hopfield)
    assert not {r.name for r in msom} & {r.name for r in hopfield}
