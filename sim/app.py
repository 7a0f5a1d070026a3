"""``cowalk``: the hydra entry point. Composes the config, validates it, runs the loop, writes the outputs.

Outputs in the run folder (``hydra.run.dir``; unique per run by default): ``metrics.json``,
``recording.rrd`` (unless ``viz=none``), ``plots/*.png``, hydra's ``.hydra/`` and log.

User mistakes (hydra composition errors, bad values, impossible physics) end with one line on stderr
naming what is wrong and the valid choices, exit code 2. ``HYDRA_FULL_ERROR=1`` shows the full traceback.
"""

from __future__ import annotations

import os
import re
import sys
import time
import traceback
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException, MissingConfigException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from wpg.errors import WpgError

from .assets import configs_dir
from .config import RunConfig, build_run, register_configs, schema_keys
from .errors import SimError

EXIT_USAGE = 2


class UserError(Exception):
    """A mistake in the user's input; its message is one line."""


# --------------------------------------------------------------------------------------------------
def run_episode(run: RunConfig, out: Path) -> dict:
    """Run one validated configuration and write metrics.json, recording.rrd and plots/ into ``out``.

    Returns:
        The metrics dictionary.
    """
    from .loop import Loop
    from .metrics import run_metrics, write_metrics
    from .plant import make_plant
    from .recording import Recorder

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
        )
        if recorder.uri:
            print(f"cowalk: serving the recording on {recorder.uri}", flush=True)
    episode = Loop(plant, run.wpg, run.scenario, recorder).run()
    if recorder is not None:
        recorder.close()
    metrics = run_metrics(run, episode, plant.name)
    write_metrics(out / "metrics.json", metrics)
    if run.viz.plots and len(episode.rows):
        from .plots import plot_episode

        plot_episode(
            episode.rows,
            out / "plots",
            f"{run.scenario.name} ({run.scenario.formulation}, {plant.name})",
            impedance=run.scenario.impedance if run.scenario.formulation == "follower" else None,
            switch_time=episode.outcome.switch_time,
        )
        plant.snapshot(out / "plots" / "robot.png")
    plant.close()
    state = (
        "interrupted"
        if episode.outcome.interrupted
        else f"fell at {episode.outcome.fall_time:.2f} s ({episode.outcome.fall_cause})"
        if episode.outcome.fell
        else "no fall"
    )
    print(
        f"cowalk: {run.scenario.name} on {plant.name}: {episode.outcome.duration:.1f} s, {state}; outputs in {out}",
        flush=True,
    )
    if recorder is not None and recorder.uri and run.viz.keep_serving and not episode.outcome.interrupted:
        print("cowalk: still serving; Ctrl-C to stop", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        recorder.disconnect()
    return metrics


def _fail(message: str) -> None:
    print(f"cowalk: error: {message}", file=sys.stderr, flush=True)
    sys.exit(EXIT_USAGE)


@hydra.main(config_path=str(configs_dir()), config_name="cowalk", version_base="1.3")
def _app(cfg: DictConfig) -> None:
    # Inside the job, a user mistake exits here (SystemExit passes through hydra without its error log).
    try:
        run = build_run(cfg)
    except (SimError, WpgError) as exc:
        _fail(str(exc))
    except OmegaConfBaseException as exc:
        _fail(_omegaconf_line(exc))
    try:
        run_episode(run, Path(HydraConfig.get().runtime.output_dir))
    except UserError as exc:
        _fail(str(exc))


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


def user_message(exc: BaseException) -> str:
    """One line describing a hydra / omegaconf composition error."""
    text = str(exc)
    if isinstance(exc, MissingConfigException):
        found = re.search(r"Could not find '([^']+)'", text)
        options = list(exc.options or [])
        if found and "/" in found.group(1):
            group, name = found.group(1).rsplit("/", 1)
            if not options:
                options = re.findall(r"^\t(\S+)$", text, flags=re.M)
            return f"unknown {group} '{name}'; valid {group}s: {', '.join(options)}"
        return _first_line(text)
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
