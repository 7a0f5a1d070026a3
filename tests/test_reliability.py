"""Never lose a result: rows streamed to rows.parquet, metrics from running statistics equal to the in-memory ones,
signals and errors that still write everything with the conventional exit status, physics instabilities named."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sim.app import EXIT_FELL, Signals, exit_status, run_episode
from sim.config import compose_run
from sim.loop import MAX_COM_SPEED, Loop, instability
from sim.metrics import Outcome, run_metrics
from sim.plant import Rows, make_plant
from sim.recording import CHUNK_SECONDS, Recorder
from sim.rowsfile import RowsWriter, columns, count_rows, read_batches, read_rows
from sim.stats import file_metrics
from sim.timing import HIGH, LOW, RESOLUTION, Durations

COWALK = str(Path(sys.executable).with_name("cowalk"))


def cowalk(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    return subprocess.run([COWALK, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def streamed_and_in_memory(tmp_path: Path, overrides: list[str]) -> tuple[dict, dict, Rows, Path]:
    """The metrics of one episode from rows.parquet (read back in batches of 37 rows, so that every running
    statistic is carried across batches) and from the rows kept in memory."""
    run = compose_run(overrides)
    path = tmp_path / "rows.parquet"
    writer = RowsWriter(path, group_rows=101)
    episode = Loop(make_plant(run), run.wpg, run.scenario, sink=writer.write).run()
    writer.close()
    name = run.plant["name"]
    return (
        file_metrics(run, path, episode.outcome, name, batch_rows=37),
        run_metrics(run, episode, name),
        episode.rows,
        path,
    )


def assert_same_metrics(streamed: dict, in_memory: dict) -> None:
    assert streamed.keys() == in_memory.keys()
    for key, value in in_memory.items():
        if key == "real_time_factor":
            continue
        got = streamed[key]
        if isinstance(value, dict):
            assert got.keys() == value.keys(), key
            assert list(got.values()) == pytest.approx(list(value.values()), rel=1e-9, abs=1e-12), key
        elif isinstance(value, list) or isinstance(value, float):
            assert got == pytest.approx(value, rel=1e-9, abs=1e-12), key
        else:
            assert got == value, key


@pytest.mark.parametrize(
    "overrides",
    [
        ["plant=lipm", "scenario=fig1a", "scenario.duration=8"],
        ["plant=lipm", "scenario=fig2_follower", "scenario.duration=6"],
        ["plant=lipm", "scenario=fig5_switch", "scenario.duration=8"],
        ["plant=mujoco", "scenario=walk_turn", "scenario.duration=3"],
        ["plant=mujoco", "scenario=fig3_leader_hands", "scenario.duration=2"],
        ["plant=mujoco", "scenario=carry_follow", "scenario.duration=2"],
    ],
    ids=["fig1a", "follower", "switch", "mujoco", "mujoco-hands", "mujoco-carry"],
)
def test_metrics_from_the_rows_file_equal_the_in_memory_ones(tmp_path, overrides):
    streamed, in_memory, _, _ = streamed_and_in_memory(tmp_path, overrides)
    assert_same_metrics(streamed, in_memory)
    assert streamed["max_zmp_violation_m"] is not None


def test_the_rows_file_holds_every_row(tmp_path):
    _, _, rows, path = streamed_and_in_memory(tmp_path, ["plant=lipm", "scenario=fig1a", "scenario.duration=3"])
    assert count_rows(path) == len(rows) == 600
    back = read_rows(path)
    for name, column in columns(rows).items():
        np.testing.assert_array_equal(columns(back)[name], column, err_msg=name)
    every_third = read_rows(path, every=3)
    np.testing.assert_array_equal(every_third.t, rows.t[::3])


def test_the_rows_file_has_full_row_groups_and_is_read_back_one_group_at_a_time(tmp_path):
    """Periods of 20 rows into row groups of 33: every group but the last is full; the batches never exceed the
    batch size nor cross a group, and give the rows back in order."""
    import pyarrow.parquet as pq

    path = tmp_path / "rows.parquet"
    writer = RowsWriter(path, group_rows=33)
    for k in range(10):
        rows = Rows.zeros(k * 0.1 + 0.005 * np.arange(20))
        rows.com[:, 0] = rows.t
        rows.contact[:, 0] = np.arange(20) % 3 == 0
        writer.write(rows)
    writer.close()
    with pq.ParquetFile(path) as f:
        sizes = [f.metadata.row_group(g).num_rows for g in range(f.num_row_groups)]
    assert sizes == [33] * 6 + [2]
    batches = list(read_batches(path, batch_rows=10))
    assert [len(b) for b in batches] == [10, 10, 10, 3] * 6 + [2]
    back = Rows.concatenate(batches)
    t = (np.arange(10)[:, None] * 0.1 + 0.005 * np.arange(20)).ravel()
    np.testing.assert_array_equal(back.t, t)
    np.testing.assert_array_equal(back.com[:, 0], t)
    np.testing.assert_array_equal(back.contact[:, 0], np.tile(np.arange(20) % 3 == 0, 10))


def test_the_loop_keeps_no_rows_when_asked():
    run = compose_run(["plant=lipm", "scenario.duration=1"])
    seen: list[int] = []
    episode = Loop(make_plant(run), run.wpg, run.scenario, sink=lambda r: seen.append(len(r)), keep_rows=False).run()
    assert len(episode.rows) == 0 and sum(seen) == 200


def test_the_recording_keeps_one_row_per_interval_of_its_rate(tmp_path):
    recorder = Recorder(tmp_path / "r.rrd", "file", rate=30.0)
    sent = []
    recorder._send_rows = lambda rows: sent.append(rows.t.copy())
    for k in range(10):  # 10 periods of 0.1 s at 200 Hz
        recorder.add_rows(Rows.zeros(k * 0.1 + 0.005 * np.arange(20)))
    recorder.flush()
    t = np.concatenate(sent)
    assert len(t) == 30 and np.all(np.diff(np.floor(t * 30 + 1e-9)) == 1)


def test_the_recording_queue_never_spans_more_than_its_chunk_time(tmp_path):
    """Flushes every CHUNK_SECONDS of simulated time: a long run queues as much as a short one (and adds chunks to
    the .rrd manifest only every CHUNK_SECONDS)."""
    recorder = Recorder(tmp_path / "r.rrd", "file", rate=30.0)
    sent = []
    recorder._send_rows = lambda rows: sent.append(rows.t.copy())
    periods = round(4 * CHUNK_SECONDS / 0.1)
    for k in range(periods):
        recorder.add_rows(Rows.zeros(k * 0.1 + 0.005 * np.arange(20)))
    assert len(sent) == 3  # the fourth chunk still queued
    recorder.flush()
    assert len(sent) == 4 and all(t[-1] - t[0] <= CHUNK_SECONDS for t in sent)
    assert sum(len(t) for t in sent) == round(4 * CHUNK_SECONDS * 30)


# --- durations in fixed memory ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "values",
    [
        np.random.default_rng(1).lognormal(np.log(0.8), 0.4, 20_000),  # IK steps [ms]
        np.concatenate([np.random.default_rng(2).uniform(1.5, 2.5, 5000), [40.0, 55.0, 90.0]]),  # outliers
        np.random.default_rng(3).exponential(0.05, 777) + 0.002,
        np.array([3.0]),
        np.array([0.7, 0.7]),
        np.array([0.1, 10.0]),
    ],
    ids=["lognormal", "outliers", "exponential", "one", "two-equal", "two-far"],
)
def test_the_durations_quantiles_are_within_the_stated_resolution_of_the_exact_ones(values):
    durations = Durations()
    for part in np.array_split(values, 7):  # added period by period
        durations.add(part)
    assert durations.count == len(values) and durations.counts.size == Durations.BINS
    assert durations.total == pytest.approx(float(np.sum(values)), rel=1e-12)
    for p in (0.0, 0.01, 0.5, 0.9, 0.99, 1.0):
        exact = float(np.percentile(values, 100 * p))
        assert abs(durations.quantile(p) - exact) <= RESOLUTION * exact * (1 + 1e-12), p
    summary = durations.summary()
    assert summary.keys() == {"median", "p99"}
    assert summary["median"] == pytest.approx(np.median(values), rel=RESOLUTION)


def test_the_durations_resolution_is_what_a_bin_gives():
    """Values spread over one bin: the median is the bin's centre, off the exact one by up to RESOLUTION; a
    single value is exact (the quantiles are clamped to the exact minimum and maximum)."""
    assert RESOLUTION == pytest.approx(0.005, rel=0.01)
    k = round(np.log(2.0 / LOW) / np.log(1.01))
    edge = LOW * 1.01**k
    durations = Durations()
    durations.add(edge * (1 + 1e-9) * np.ones(9))  # all at the bin's lower edge
    durations.add(edge * 1.01 * (1 - 1e-9))  # and one at its upper edge, for the maximum
    assert durations.quantile(0.5) == pytest.approx(edge * 1.01**0.5, rel=1e-9)
    assert durations.quantile(0.5) / (edge * (1 + 1e-9)) - 1 == pytest.approx(RESOLUTION, rel=1e-6)
    single = Durations()
    single.add(2.345)
    assert single.quantile(0.5) == single.quantile(0.99) == 2.345
    outside = Durations()
    outside.add([0.0, HIGH * 10])
    assert outside.quantile(0.0) == 0.0 and outside.quantile(1.0) == HIGH * 10
    assert Durations().summary() is None
    with pytest.raises(ValueError, match=r"durations must be finite and >= 0 ms; got -1\.0"):
        Durations().add([1.0, -1.0])


# --- the exit status, signals and errors ---------------------------------------------------------------------
def test_exit_status_names_how_the_run_ended():
    assert exit_status({"fell": False, "error": None, "interrupted": False}, None) == 0
    assert exit_status({"fell": True, "error": None, "interrupted": False}, None) == EXIT_FELL
    assert exit_status({"fell": False, "error": "RuntimeError: x", "interrupted": False}, None) == 1
    assert exit_status({"interrupted": True}, "SIGTERM") == 143
    assert exit_status({"interrupted": True}, None) == 130


def test_a_signal_while_the_outputs_are_written_is_only_recorded():
    signals = Signals()
    signals.deferring()
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # delivered by now; no KeyboardInterrupt
        assert signals.received == "SIGINT"
    finally:
        signals.restore()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_the_episode_writes_everything_and_exits_128_plus_it(tmp_path, sig, status):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [COWALK, "plant=lipm", "scenario.duration=600", f"hydra.run.dir={out}"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not (out / "recording.rrd").exists() and time.monotonic() < deadline:  # the episode has begun
        time.sleep(0.1)
    time.sleep(1.0)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == status, stderr
    assert "Traceback" not in stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["interrupted"] and 0.0 < metrics["duration_s"] < 600
    assert {p.name for p in (out / "plots").glob("*.png")} == {"com_zmp.png", "wrench.png"}
    assert count_rows(out / "rows.parquet") == round(metrics["duration_s"] / 0.005)


@pytest.mark.parametrize("held", [True, False], ids=["held", "unheld"])
def test_a_signal_inside_the_sink_leaves_the_rows_file_and_duration_s_together(tmp_path, held):
    """SIGTERM sent from inside the sink, right after the rows file took the third period: held, the loop ends
    with duration_s at that period's end; without the held section (the control) the file is a period ahead."""
    run = compose_run(["plant=lipm", "scenario.duration=2"])
    writer = RowsWriter(tmp_path / "rows.parquet")
    calls = []

    def sink(rows):
        writer.write(rows)
        calls.append(len(rows))
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGTERM)

    signals = Signals()
    signals.interrupting()
    try:
        loop = Loop(make_plant(run), run.wpg, run.scenario, sink=sink, atomic=signals.held if held else None)
        outcome = loop.run().outcome
    finally:
        signals.restore()
    writer.close()
    assert outcome.interrupted and signals.received == "SIGTERM" and len(calls) == 3
    rows = count_rows(tmp_path / "rows.parquet")
    assert rows == 60
    if held:
        assert outcome.duration == 0.3 and rows == round(outcome.duration / 0.005)
    else:
        assert outcome.duration == 0.2  # what the held section prevents


def test_a_held_section_raises_once_at_its_end_and_not_after_an_error():
    signals = Signals()
    signals.interrupting()
    try:
        done = []
        with pytest.raises(KeyboardInterrupt):
            with signals.held():
                os.kill(os.getpid(), signal.SIGINT)
                done.append("after the signal")
        assert done == ["after the signal"]
        with signals.held():  # nothing pending any more
            pass
        with pytest.raises(RuntimeError, match="the sink failed"):  # the error is what escapes
            with signals.held():
                os.kill(os.getpid(), signal.SIGINT)
                raise RuntimeError("the sink failed")
        with signals.held():
            pass
    finally:
        signals.restore()
    assert signals.received == "SIGINT"


class _BrokenPlant:
    """A plant whose run raises after two periods (an error of the whole-body layer, say)."""

    def __init__(self, plant, after: int = 2):
        self.plant, self.after = plant, after
        self.name = plant.name

    def __getattr__(self, name):
        return getattr(self.plant, name)

    def run(self, plan, t0, t1):
        if self.after == 0:
            raise RuntimeError("the IK diverged")
        self.after -= 1
        return self.plant.run(plan, t0, t1)


def test_an_error_that_escapes_the_loop_is_written_in_metrics_json(tmp_path, monkeypatch):
    import sim.plant

    real = sim.plant.make_plant
    monkeypatch.setattr(sim.plant, "make_plant", lambda run: _BrokenPlant(real(run)))
    run = compose_run(["plant=lipm", "viz=none"])
    metrics, status = run_episode(run, tmp_path)
    assert status == 1
    written = json.loads((tmp_path / "metrics.json").read_text())
    assert written["error"] == "RuntimeError: the IK diverged"
    assert written["duration_s"] == pytest.approx(0.2) and not written["fell"]


def test_a_teleported_or_non_finite_com_is_a_physics_instability():
    rows = Rows.zeros(0.005 * np.arange(4))
    assert instability(rows, None) is None
    rows.com[2:, 0] = 0.2  # 0.2 m in 5 ms: 40 m/s
    assert "physics instability" in instability(rows, None) and f"> {MAX_COM_SPEED:g} m/s" in instability(rows, None)
    rows.com[:] = 0.0
    assert "physics instability" in instability(rows, np.array([0.3, 0.0, 0.0]))
    rows.com[1, 1] = np.nan
    assert instability(rows, None) == "physics instability: the CoM is not finite"


class _TeleportingPlant(_BrokenPlant):
    def run(self, plan, t0, t1):
        rows = self.plant.run(plan, t0, t1)
        if t0 > 0.25:
            rows.com[:, 2] = 0.1  # what MuJoCo's reset after a bad QACC looks like: the robot elsewhere
        return rows


def test_the_loop_ends_on_a_physics_instability_and_says_so():
    run = compose_run(["plant=lipm"])
    outcome = Loop(_TeleportingPlant(make_plant(run)), run.wpg, run.scenario).run().outcome
    assert outcome.fell and outcome.fall_cause.startswith("physics instability")
    assert outcome.fall_time == 0.4  # no float noise (0.30000000000000004 + 0.1)


def test_a_fall_exits_3_and_is_marked(tmp_path):
    out = tmp_path / "run"
    proc = cowalk(
        "plant=lipm",
        "scenario=walk_forward",
        "scenario.duration=6",
        "wpg.feet.reach_x=0.05",
        "scenario.wrenches=[{point:com,force:[300,0,0],torque:[0,0,0],start:0.5,ramp:0.1,end:null}]",
        f"hydra.run.dir={out}",
        cwd=tmp_path,
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fell"], metrics
    assert proc.returncode == EXIT_FELL, proc.stderr
    assert repr(metrics["fall_time_s"]) == repr(round(metrics["fall_time_s"], 6))


def test_outcome_defaults_record_no_error():
    outcome = Outcome()
    assert outcome.error is None and outcome.ik_ms.count == outcome.wpg_tick_ms.count == 0


def test_the_rows_file_and_the_recording_take_the_same_rows(tmp_path):
    """The writer's row groups (here every 50 rows) leave the rows the recording gets intact."""
    run = compose_run(["plant=lipm", "scenario.duration=1"])
    writer = RowsWriter(tmp_path / "rows.parquet", group_rows=50)
    recorder = Recorder(tmp_path / "r.rrd", "file", rate=200.0)
    outcome = Loop(make_plant(run), run.wpg, run.scenario, recorder, sink=writer.write, keep_rows=False).run().outcome
    recorder.close()
    writer.close()
    assert outcome.error is None and count_rows(tmp_path / "rows.parquet") == 200


def test_progress_shows_on_a_terminal_only_outside_ci(monkeypatch):
    import io

    from sim import progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.delenv("CI", raising=False)
    assert progress.interactive(Terminal()) and not progress.interactive(io.StringIO())
    monkeypatch.setenv("CI", "true")
    assert not progress.interactive(Terminal())
    monkeypatch.setattr(progress, "START_AFTER", 0.0)
    stream = Terminal()
    shown = progress.Progress(20.0, stream)
    shown(Outcome(), 2.5)
    shown.close()
    assert stream.getvalue().startswith("\rcowalk: 2.5 / 20 s simulated, real time x") and stream.getvalue()[-1] == "\n"


def test_the_plots_mark_a_fall(tmp_path, monkeypatch):
    import matplotlib.axes

    from sim.plots import plot_episode

    marks = []
    real = matplotlib.axes.Axes.axvline
    monkeypatch.setattr(
        matplotlib.axes.Axes, "axvline", lambda ax, x, **kw: marks.append((x, kw.get("label"))) or real(ax, x, **kw)
    )
    plot_episode(Rows.zeros(0.005 * np.arange(100)), tmp_path, "fall", fall_time=0.4)
    assert marks == [(0.4, "fall (0.40 s)")] * 4  # x and y of com_zmp.png, force and torque of wrench.png
