"""``cowalk``: the hydra entry point. Composes the config, validates it, runs the loop, writes the outputs.

Outputs in the run folder (``hydra.run.dir``; unique per run by default): ``metrics.json``,
``recording.rrd`` (unless ``viz=none``), ``plots/*.png``, hydra's ``.hydra/`` and log.

User mistakes (hydra composition errors, bad values, impossible physics) end with one line on stderr
naming what is wrong and the valid choices, exit code 2. ``HYDRA_FULL_ERROR=1`` shows the full traceback.
"""

from __future__ import annotations

import importlib.metadata
import math
import os
import re
import shutil
import signal
import sys
import threading
import time
import traceback
from pathlib import Path

import hydra
import yaml
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException, MissingConfigException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from wpg.errors import WpgError

from .assets import configs_dir
from .config import RunConfig, build_run, command_warnings, register_configs, schema_keys
from .errors import SimError
from .metrics import write_metrics

EXIT_USAGE = 2


class UserError(Exception):
    """A mistake in the user's input; its message is one line."""


# --------------------------------------------------------------------------------------------------
EXIT_ERROR = 1  # something escaped the loop (its error is in metrics.json)
EXIT_FELL = 3  # the robot fell (a single run; the jobs of a sweep do not exit)
EXIT_SIGNAL = {"SIGINT": 130, "SIGTERM": 143}  # interrupted, everything written
PLOT_ROWS = 20_000  # at most this many rows (one in k) go to the plots


class Signals:
    """SIGINT and SIGTERM (a scheduler, ``timeout``) during the episode interrupt it like Ctrl-C; while the outputs
    are written afterwards they are only recorded, so metrics.json, the recording and the plots are complete.
    Inside :meth:`held` (the loop's rows file and duration_s, updated together) an interrupting signal is held and
    raised when the section ends.

    Only the main thread can install handlers; elsewhere (a thread pool) this does nothing.
    """

    def __init__(self) -> None:
        self.received: str | None = None
        self._saved: dict = {}
        self._holding = False  # inside held(): a signal only sets _pending
        self._pending = False

    def _install(self, raising: bool) -> None:
        if threading.current_thread() is not threading.main_thread():
            return

        def handler(number, frame):
            self.received = self.received or signal.Signals(number).name
            if raising:
                if self._holding:
                    self._pending = True
                else:
                    raise KeyboardInterrupt

        for sig in (signal.SIGINT, signal.SIGTERM):
            previous = signal.signal(sig, handler)
            self._saved.setdefault(sig, previous)

    def interrupting(self) -> None:
        """From now on a signal raises KeyboardInterrupt (the loop ends the episode)."""
        self._install(raising=True)

    def deferring(self) -> None:
        """From now on a signal is only recorded."""
        self._install(raising=False)

    def held(self) -> _Held:
        """A section no signal interrupts: one that comes inside raises KeyboardInterrupt as the section ends."""
        return _Held(self)

    def restore(self) -> None:
        """The handlers from before."""
        for sig, previous in self._saved.items():
            signal.signal(sig, previous)
        self._saved = {}


class _Held:
    """The context manager of :meth:`Signals.held`."""

    def __init__(self, signals: Signals) -> None:
        self.signals = signals

    def __enter__(self) -> None:
        self.signals._holding = True

    def __exit__(self, kind, value, traceback) -> None:
        signals = self.signals
        signals._holding = False  # a signal from here on raises in the handler: the section is complete
        if signals._pending:
            signals._pending = False
            if kind is None:
                raise KeyboardInterrupt


def exit_status(metrics: dict, received: str | None) -> int:
    """The exit status of a single run: 130 / 143 interrupted by SIGINT / SIGTERM, 1 an error escaped the loop,
    3 the robot fell, 0 otherwise."""
    if received is not None or metrics.get("interrupted"):
        return EXIT_SIGNAL.get(received or "SIGINT", EXIT_SIGNAL["SIGINT"])
    if metrics.get("error"):
        return EXIT_ERROR
    return EXIT_FELL if metrics.get("fell") else 0


def run_episode(run: RunConfig, out: Path, provenance: dict | None = None) -> tuple[dict, int]:
    """Run one validated configuration and write metrics.json, rows.parquet, recording.rrd and plots/ into ``out``.

    The rows stream to ``rows.parquet`` as the episode runs (memory stays flat); metrics and plots are computed
    from that file afterwards. A signal or an error never loses them (:class:`Signals`).

    Args:
        run: the validated configuration.
        out: the run folder.
        provenance: fields added to metrics.json (version, solver, overrides, ...).

    Returns:
        The metrics dictionary and the exit status of a single run (:func:`exit_status`).
    """
    from .loop import Loop
    from .plant import make_plant
    from .progress import Progress, interactive
    from .recording import Recorder
    from .rowsfile import RowsWriter
    from .stats import file_metrics

    out.mkdir(parents=True, exist_ok=True)
    try:
        plant = make_plant(run)
    except (SimError, WpgError) as exc:
        raise UserError(str(exc)) from None
    sole_half = [run.wpg.feet.sole_half_length, run.wpg.feet.sole_half_width]
    recorder = None
    if run.viz.mode != "none":
        recorder = Recorder(
            out / "recording.rrd",
            run.viz.mode,
            host=run.viz.host,
            port=run.viz.port,
            sole_half=sole_half,
            com_height=run.wpg.model.com_height,
            rate=run.viz.rate,
            wrench_reference=run.scenario.plans_wrench,
        )
        if recorder.uri:
            print(f"cowalk: serving the recording on {recorder.uri}", flush=True)
    signals = Signals()
    writer = RowsWriter(out / "rows.parquet")
    progress = Progress(run.scenario.duration) if interactive() else None
    signals.interrupting()
    try:
        episode = Loop(
            plant,
            run.wpg,
            run.scenario,
            recorder,
            sink=writer.write,
            keep_rows=False,
            progress=progress,
            atomic=signals.held,
        ).run()
    finally:
        signals.deferring()
    try:
        if progress is not None:
            progress.close()
        outcome = episode.outcome
        if recorder is not None:
            recorder.close()
        writer.close()
        metrics = {**file_metrics(run, out / "rows.parquet", outcome, plant.name), **(provenance or {})}
        write_metrics(out / "metrics.json", metrics)
        if run.viz.plots and writer.rows:
            _plots(run, plant, out, writer.rows, outcome)
        plant.close()
        state = (
            f"interrupted ({signals.received or 'SIGINT'})"
            if outcome.interrupted
            else f"error: {outcome.error}"
            if outcome.error
            else f"fell at {outcome.fall_time:.2f} s ({outcome.fall_cause})"
            if outcome.fell
            else "no fall"
        )
        print(
            f"cowalk: {run.scenario.name} on {plant.name}: {outcome.duration:.1f} s, {state}; outputs in {out}",
            flush=True,
        )
    finally:
        signals.restore()
    if recorder is not None and recorder.uri and run.viz.keep_serving and not outcome.interrupted:
        print("cowalk: still serving; Ctrl-C to stop (viz.keep_serving=false: exit after the episode)", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        recorder.disconnect()
    return metrics, exit_status(metrics, signals.received)


def _plots(run: RunConfig, plant, out: Path, rows: int, outcome) -> None:
    """plots/*.png from rows.parquet (one row in k, at most PLOT_ROWS), and the still of the robot."""
    from .plots import plot_episode
    from .rowsfile import read_rows

    gait = ", adaptive gait" if run.wpg.gait.adapt else ""
    plot_episode(
        read_rows(out / "rows.parquet", every=max(1, math.ceil(rows / PLOT_ROWS))),
        out / "plots",
        f"{run.scenario.name} ({run.scenario.formulation}{gait}, {plant.name})",
        impedance=run.scenario.impedance if run.scenario.formulation == "follower" else None,
        switch_time=outcome.switch_time,
        fall_time=outcome.fall_time,
    )
    plant.snapshot(out / "plots" / "robot.png")


def _fail(message: str) -> None:
    print(f"cowalk: error: {message}", file=sys.stderr, flush=True)
    sys.exit(EXIT_USAGE)


@hydra.main(config_path=str(configs_dir()), config_name="cowalk", version_base="1.3")
def _app(cfg: DictConfig) -> dict:
    """One job. A single run exits with :func:`exit_status` (2 for a user mistake, its folder removed); a job of
    a sweep returns its metrics and never exits, a mistake or an error recorded in its metrics.json."""
    hydra_cfg = HydraConfig.get()
    out = Path(hydra_cfg.runtime.output_dir)
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    provenance = _provenance(list(hydra_cfg.overrides.task), cfg)
    try:
        run = build_run(cfg)
        for line in command_warnings(run):
            print(f"cowalk: warning: {line}; expect a fall", file=sys.stderr, flush=True)
        metrics, status = run_episode(run, out, provenance)
    except (SimError, WpgError, UserError) as exc:
        message = str(exc)
    except OmegaConfBaseException as exc:
        message = _omegaconf_line(exc)
    else:
        if status and not multirun:
            sys.exit(status)
        return metrics
    if not multirun:
        _remove_empty_run_folder(out)
        _fail(message)
    metrics = {"error": message, **provenance}
    write_metrics(out / "metrics.json", metrics)
    print(f"cowalk: error: {message}", file=sys.stderr, flush=True)
    return metrics


def _provenance(overrides: list[str], cfg: DictConfig) -> dict:
    """What produced a metrics.json: the cowalk version, the solver, the seed and the command-line overrides."""
    try:
        version = importlib.metadata.version("cowalk")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    seed = OmegaConf.select(cfg, "scenario.seed")
    return {
        "cowalk_version": version,
        "solver": OmegaConf.select(cfg, "wpg.solver"),
        "seed": seed if isinstance(seed, int) else None,
        "overrides": overrides,
    }


def _remove_empty_run_folder(out: Path) -> None:
    """Remove a run folder that holds nothing but hydra's ``.hydra/`` and its log, and its two parents if that
    leaves them empty (a refused run leaves nothing)."""
    if not out.is_dir() or any(p.name not in (".hydra", "app.log", "_app.log") for p in out.iterdir()):
        return
    shutil.rmtree(out, ignore_errors=True)
    for parent in list(out.parents)[:2]:  # outputs/DATE/, when the removed folder was their only content
        if parent == Path.cwd() or not parent.is_dir() or any(parent.iterdir()):
            break
        parent.rmdir()


# --------------------------------------------------------------------------------------------------
def _first_line(text: str) -> str:
    return next((line.strip() for line in str(text).splitlines() if line.strip()), "invalid input")


def _omegaconf_line(exc: OmegaConfBaseException) -> str:
    key = getattr(exc, "full_key", None)
    message = _first_line(str(exc))
    return f"{key}: {message}" if key else message


def _unknown_key_line(key: str) -> str:
    parent = key.rsplit(".", 1)[0] if "." in key else ""
    valid = schema_keys(parent)
    where = f"'{parent}'" if parent else "the config"
    tail = f"; valid keys in {where}: {', '.join(valid)}" if valid else ""
    return f"unknown key '{key}'{tail}"


def _scenario_names() -> list[str]:
    from .assets import scenarios_dir

    return sorted(p.stem for p in Path(scenarios_dir()).glob("*.yaml"))


def _bare_word_line(word: str) -> str:
    """A command-line word that is no override: suggest ``scenario=word`` when it names a scenario."""
    names = _scenario_names()
    if word in names:
        return f"'{word}' is not an override (key=value); did you mean scenario={word}?"
    return f"'{word}' is not an override (key=value), e.g. scenario=NAME; valid scenarios: {', '.join(names)}"


def yaml_line(exc: yaml.YAMLError) -> str:
    """One line for a YAML syntax error in a scenario file: file, line, column and what is wrong."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or _first_line(str(exc))
    if mark is None:
        return f"YAML syntax error: {problem}"
    context = getattr(exc, "context", None)
    where = f" ({context})" if context else ""
    return f"{mark.name}:{mark.line + 1}:{mark.column + 1}: YAML syntax error: {problem}{where}"


def user_message(exc: BaseException) -> str:
    """One line describing a hydra / omegaconf composition error."""
    text = str(exc)
    if isinstance(exc, MissingConfigException):
        found = re.search(r"Could not find '([^']+)'", text)
        options = list(exc.options or [])
        if found and "/" in found.group(1):
            group, name = found.group(1).split("/", 1)  # the group is the first part: a name may be a path
            if not options:
                options = re.findall(r"^\t(\S+)$", text, flags=re.M)
            hint = ""
            if group == "scenario" and ("/" in name or name.endswith((".yaml", ".yml"))):
                hint = "; a file of your own: --config-dir DIR with DIR/scenario/NAME.yaml, then scenario=NAME"
            return f"unknown {group} '{name}'; valid {group}s: {', '.join(options)}{hint}"
        return _first_line(text)
    bare = re.search(r"Error parsing override '([^'=]+)'", text)
    if bare:
        return _bare_word_line(bare.group(1))
    cause = exc.__cause__
    override = re.search(r"Could not override '([^']+)'", text)
    if override:
        key = override.group(1)
        if cause is not None and re.search(r"Key '[^']*' (is )?not in", str(cause)):
            return _unknown_key_line(key)
        return f"bad value for '{key}': {_first_line(str(cause) if cause else text)}"
    if isinstance(cause, OmegaConfBaseException):
        return _omegaconf_line(cause)
    if isinstance(exc, OmegaConfBaseException):
        return _omegaconf_line(exc)
    return _first_line(text)


def main() -> None:
    """Console script ``cowalk``: run hydra; report user mistakes in one line, exit code 2."""
    register_configs()
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        _app()
        return
    os.environ["HYDRA_FULL_ERROR"] = "1"  # hydra re-raises instead of printing; we report below
    try:
        _app()
    except (HydraException, OmegaConfBaseException) as exc:
        _fail(user_message(exc))
    except yaml.YAMLError as exc:
        _fail(yaml_line(exc))
    except (AssertionError, AttributeError) as exc:
        if not _raised_by_omegaconf(exc):
            raise
        _fail(NULL_SECTION)


NULL_SECTION = (
    "an override reaches into a section the scenario sets to null (wrench_variable, switch, partner), which "
    "omegaconf cannot update; use a scenario where that section is set"
)


def _raised_by_omegaconf(exc: BaseException) -> bool:
    """True when omegaconf itself raised ``exc`` while hydra applied the overrides (a null section updated with
    a dotted key ends in an AssertionError or AttributeError inside omegaconf, not in an OmegaConfBaseException)."""
    frames = traceback.extract_tb(exc.__traceback__)
    return bool(frames) and f"{os.sep}omegaconf{os.sep}" in frames[-1].filename


if __name__ == "__main__":
    main()
