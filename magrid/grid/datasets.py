"""Grid2Op datasets given as paths: recognise their power network, or build what a named grid ships.

A user brings a dataset directory (the full L2RPN data, or a grid magrid has never seen) as
``--env PATH``.  Without help it would get every configuration Grid2Op enumerates (72,957 on the
118-bus grid instead of the shipped 2,220) and a textbook voltage band, so greedy and the critics
would face a 30x larger action space and the safety metrics of the same grid would differ between a
name and a path.  Here:

* The *fingerprint* of a dataset hashes its power network only: substations, elements per substation
  in topology order, element names and where they connect; never the time series or thermal limits.
  A path whose fingerprint equals a named grid's (``configs/grids.yaml``) takes that grid's action
  sets, voltage band, danger threshold and augmentation; it keeps its own time series and splits.
* An unknown network gets, on first use, reduced action sets built from stressed states of its
  training split (:mod:`magrid.grid.action_builder`) and a voltage band calibrated on the same
  do-nothing pass, cached under ``$MAGRID_CACHE/datasets/<fingerprint>/`` (default
  ``~/.cache/magrid``), and whether safe mode reconnects lines there (:func:`decide_reconnect`: safe
  mode's checked reconnection against doing nothing on the same split).  ``magrid actions build`` and
  ``magrid calibrate`` rebuild them.
* Splits: the chronics sorted by name, the last fifth evaluates (at least one), the rest trains, unless
  a split file (``--split FILE`` or ``$MAGRID_SPLIT``) lists them; see :func:`load_split_file`.

One line on stderr says, once per process and path, what a path resolved to.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from magrid.config import (
    DatasetBuildConfig,
    DatasetRecord,
    EpisodeSpec,
    GridConfig,
    SplitConfig,
    TrainConfig,
    VoltageBand,
    dataset_build_defaults,
    dataset_record,
    default_voltage_band,
    known_grids,
    load_yaml,
    validated,
)
from magrid.errors import MagridInputError
from magrid.grid.action_builder import find_stressed_states, reduce_action_sets
from magrid.grid.actions import ActionSets
from magrid.grid.make import (
    chronic_names,
    do_nothing_observations,
    make_backend,
    make_env,
    reset_episode,
    training_episodes,
)
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import safe_reconnection
from magrid.io import atomic_write_text

ACTIONS_FILE = "actions.npz"
BAND_FILE = "voltage_band.yaml"
SAFE_MODE_FILE = "safe_mode.yaml"
# what played "reconnect" in the decision (decide_reconnect): a cache decided by another is decided again
SAFE_MODE_RULE = "safe mode's checked reconnection out of danger"
SPLIT_ENV = "MAGRID_SPLIT"

_RESOLVED: dict[tuple[str, str | None], GridConfig] = {}
_NAMED: dict[str, str] = {}


def cache_dir() -> Path:
    """magrid's cache folder (``$MAGRID_CACHE``, default ``~/.cache/magrid``), as the LLM cache uses."""
    return Path(os.environ.get("MAGRID_CACHE", Path.home() / ".cache" / "magrid"))


def dataset_cache(fingerprint: str) -> Path:
    return cache_dir() / "datasets" / fingerprint


# -- fingerprints -----------------------------------------------------------------------------------
def assets_folder(grid: GridConfig) -> Path:
    """Where an unknown network's built action sets, band and safe mode live: its fingerprint's folder
    for the default split, a subfolder per split file (by the chronics it lists) otherwise.

    Each is built on its own split's training chronics only: one folder for every split would let a
    chronic that one split holds out have shaped the sets, band and safe mode another split evaluates
    with (held-out episodes are for final numbers only).
    """
    assert grid.fingerprint is not None
    folder = dataset_cache(grid.fingerprint)
    if grid.split_file is None or grid.splits is None:
        return folder
    listed = json.dumps(grid.splits.model_dump(mode="json"), sort_keys=True)
    return folder / f"split-{hashlib.sha256(listed.encode()).hexdigest()[:12]}"


def fingerprint(env: Any) -> str:
    """A short hash of the power network of ``env``: what the action sets and the agents depend on.

    Substations, elements per substation in topology order and element names decide which bus
    configurations exist and what every action index means; the time series, limits and parameters do
    not, so they are left out (the full and the small dataset of one competition match).
    """
    cls = type(env)

    def names(attr: str) -> list[str]:
        return [str(n) for n in getattr(cls, attr, [])]

    def ints(attr: str) -> list[int]:
        return [int(v) for v in np.asarray(getattr(cls, attr, []))]

    network = {
        "sub": names("name_sub"),
        "sub_info": ints("sub_info"),
        "load": names("name_load"),
        "load_sub": ints("load_to_subid"),
        "gen": names("name_gen"),
        "gen_sub": ints("gen_to_subid"),
        "line": names("name_line"),
        "line_or_sub": ints("line_or_to_subid"),
        "line_ex_sub": ints("line_ex_to_subid"),
        "storage": names("name_storage"),
        "storage_sub": ints("storage_to_subid"),
        "topology": np.asarray(cls.grid_objects_types).astype(int).tolist(),
    }
    return hashlib.sha256(json.dumps(network, sort_keys=True).encode()).hexdigest()[:16]


def _grid2op_version() -> str:
    import grid2op

    return str(grid2op.__version__)


def named_fingerprints() -> dict[str, str]:
    """Fingerprint of every named grid, computed once and kept in the cache (keyed by grid2op version)."""
    path = cache_dir() / "fingerprints.json"
    stored: dict[str, str] = {}
    if path.exists():
        try:
            stored = json.loads(path.read_text())
        except ValueError:
            stored = {}
    changed = False
    for grid in known_grids().values():
        key = f"{_grid2op_version()}:{grid.dataset}:{int(grid.test)}"
        if key not in _NAMED:
            if key in stored:
                _NAMED[key] = stored[key]
            else:
                env = make_env(grid)
                _NAMED[key] = fingerprint(env)
                env.close()
                changed = True
        stored[key] = _NAMED[key]
    if changed:
        atomic_write_text(path, json.dumps(stored, indent=1, sort_keys=True))
    return {
        name: _NAMED[f"{_grid2op_version()}:{g.dataset}:{int(g.test)}"] for name, g in known_grids().items()
    }


def match_named(fp: str, path: Path) -> list[str]:
    """The named grids with this fingerprint, best first.

    Two named grids can share a network (``ieee36`` and ``ieee36-neurips``); the one whose dataset name
    the folder's name starts with comes first, else the order of ``configs/grids.yaml``.
    """
    grids = known_grids()
    hits = [name for name, other in named_fingerprints().items() if other == fp]
    folder = path.name.lower()
    return sorted(hits, key=lambda n: (not folder.startswith(grids[n].dataset.lower()), list(grids).index(n)))


# -- splits -----------------------------------------------------------------------------------------
def load_split_file(path: str | Path, chronics: list[str]) -> SplitConfig:
    """Train and eval episodes of a dataset from a YAML file of chronic names.

    The file holds ``eval:`` and optionally ``train:``, each a list of chronic names (the folder names
    under ``chronics/``) or of mappings ``{chronic: NAME, start: STEP, length: STEPS}``; without
    ``train:`` every chronic not in ``eval:`` trains::

        eval: [2050-12-26_0, 2050-12-26_1]
        train: [2050-01-03_0, {chronic: 2050-01-10_0, length: 2016}]
    """
    path = Path(path)
    raw = load_yaml(path)
    unknown_keys = set(raw) - {"train", "eval"}
    if unknown_keys or "eval" not in raw:
        raise MagridInputError(
            f"--split {path}: needs an 'eval:' list of chronic names and optionally 'train:' "
            f"(found keys: {', '.join(sorted(raw)) or 'none'})"
        )

    def specs(key: str) -> list[EpisodeSpec]:
        entries = raw.get(key) or []
        if not isinstance(entries, list) or not entries:
            raise MagridInputError(f"--split {path}: '{key}:' must be a non-empty list of chronic names")
        out = []
        for entry in entries:
            data = {"chronic": str(entry)} if not isinstance(entry, dict) else {**entry}
            data["chronic"] = str(data.get("chronic", ""))
            spec = validated(EpisodeSpec, data, f"--split {path}: {key}")
            if spec.chronic not in chronics:
                shown = ", ".join(chronics[:6]) + (", ..." if len(chronics) > 6 else "")
                raise MagridInputError(
                    f"--split {path}: {key}: chronic {spec.chronic!r} is not in the dataset; valid: {shown}"
                )
            out.append(spec)
        return out

    evals = specs("eval")
    if "train" in raw:
        train = specs("train")
    else:
        held = {s.chronic for s in evals}
        train = [EpisodeSpec(chronic=c) for c in chronics if c not in held] or evals
    return SplitConfig(train=train, eval=evals)


def sorted_splits(chronics: list[str]) -> SplitConfig:
    """The default split of a dataset path: chronics sorted, the last fifth (at least one) evaluates."""
    names = sorted(chronics)
    n_eval = max(1, len(names) // 5)
    specs = [EpisodeSpec(chronic=n) for n in names]
    return SplitConfig(train=specs[:-n_eval] or specs, eval=specs[-n_eval:])


def sampled_train(grid: GridConfig, chronics: list[str], count: int) -> GridConfig:
    """``grid`` with at most ``count`` of its training episodes, evenly spaced: what a build plays.

    A full dataset holds hundreds of time series of thousands of steps; a sample of them finds
    stressed states and voltage extremes at a fraction of the cost.
    """
    splits = grid.splits or sorted_splits(chronics)
    train = splits.train
    if len(train) > count:
        picks = np.unique(np.linspace(0, len(train) - 1, count).round().astype(int))
        train = [train[i] for i in picks]
    return grid.model_copy(update={"splits": splits.model_copy(update={"train": train})})


# -- loading and resolving ----------------------------------------------------------------------------
def load_dataset_env(path: Path, what: str) -> Any:
    """A grid2op environment on the dataset at ``path``; a failure is one line naming the dataset."""
    import grid2op

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return grid2op.make(str(path), backend=make_backend("lightsim2grid"))
    except MagridInputError:
        raise
    except Exception as error:  # any failure of grid2op or the backend is the input's
        first = (str(error).strip().splitlines() or [""])[0][:160]
        raise MagridInputError(
            f"--env {what}: grid2op {_grid2op_version()} with lightsim2grid cannot load this dataset "
            f"({type(error).__name__}: {first}); check the dataset's grid2op version and files"
        ) from None


def _chronics(env: Any) -> list[str]:
    return chronic_names(env)


def resolve_dataset(
    path: Path,
    what: str,
    split_file: str | None = None,
    settings: DatasetBuildConfig | None = None,
    build: bool = True,
) -> GridConfig:
    """The :class:`GridConfig` of a dataset directory: a named grid's settings, or built ones.

    Memoised per process, path and split file, so every module that resolves the same ``--env`` sees
    one answer and the one line is printed once.  ``build=False`` (the explicit rebuild commands)
    leaves a missing cache missing: the sets then fall back to every configuration and the band to the
    default.
    """
    path = path.resolve()
    split_file = str(Path(split_file).resolve()) if split_file else None
    key = (str(path), split_file)
    if build and key in _RESOLVED:
        return _RESOLVED[key]
    env = load_dataset_env(path, what)
    try:
        fp = fingerprint(env)
        chronics = _chronics(env)
        splits = load_split_file(split_file, chronics) if split_file else None
        hits = match_named(fp, path)
        base = {
            "name": path.name,
            "dataset": str(path),
            "test": False,
            "fingerprint": fp,
            "split_file": split_file,
            "splits": splits,
        }
        if hits:
            named = known_grids()[hits[0]]
            grid = named.model_copy(
                update={
                    **base,
                    "description": f"Grid2Op dataset at {path} (the network of {named.name})",
                    "episode_length": None,  # its own time series: episodes as long as its chronics
                    "action_sets": named.action_sets or named.name,
                    "recognised": named.name,
                }
            )
            also = f" (also the network of {', '.join(hits[1:])})" if hits[1:] else ""
            announce(
                f"{what}: recognised the network of {named.name}{also} (fingerprint {fp}): its action sets, "
                f"voltage band {named.voltage_band.low:.3f}-{named.voltage_band.high:.3f} pu and danger "
                f"threshold {named.danger_rho}; this dataset's {len(chronics)} time series",
                key=f"resolved {key}",
            )
        else:
            grid = GridConfig(
                **base,
                description=f"Grid2Op dataset at {path} (a network magrid does not name)",
                voltage_band=default_voltage_band(),
            )
            folder = assets_folder(grid)
            need_sets, need_band = not (folder / ACTIONS_FILE).exists(), not (folder / BAND_FILE).exists()
            state = "cached"
            if build and (need_sets or need_band):
                announce(
                    f"{what}: no named grid has this network (fingerprint {fp}); first use: building its "
                    f"action sets and voltage band into {folder}"
                )
                settings = settings or dataset_build_defaults()
                if need_sets and need_band:
                    build_assets(grid, env, settings, chronics)
                elif need_sets:
                    build_action_sets(grid, env, settings, chronics).save(folder / ACTIONS_FILE)
                else:
                    band, info = calibrate(grid, env, settings, chronics)
                    write_band(folder, band, info)
                state = "built now"
            if build and not safe_mode_decided(folder):
                if state == "cached":  # a cache from before the decision (or its rule): only it is missing
                    announce(f"{what}: deciding whether safe mode reconnects lines on this network")
                    state = "cached, safe mode decided now"
                reconnect, info = decide_reconnect(grid, env, settings or dataset_build_defaults(), chronics)
                write_safe_mode(folder, reconnect, info)
            update: dict[str, Any] = {}
            if (folder / SAFE_MODE_FILE).exists():
                update["reconnect"] = read_safe_mode(folder)
            if (folder / BAND_FILE).exists():
                update["voltage_band"] = read_band(folder)
            if (folder / ACTIONS_FILE).exists():
                update["action_sets"] = str(folder / ACTIONS_FILE)
            grid = grid.model_copy(update=update)
            if build:
                band = grid.voltage_band
                lines = "reconnects lines" if grid.reconnect else "leaves cut lines out"
                announce(
                    f"{what}: no named grid has this network (fingerprint {fp}); action sets, voltage "
                    f"band {band.low:.3f}-{band.high:.3f} pu and safe mode ({lines}) {state} ({folder})",
                    key=f"resolved {key}",
                )
    finally:
        env.close()
    if build:
        _RESOLVED[key] = grid
    return grid


ANNOUNCED_ENV = "MAGRID_ANNOUNCED"  # what this process and its parents said: worker processes inherit it


def forget() -> None:
    """Drop the per-process memo and what was announced (after a rebuild, or in tests that move the
    cache): the next resolution says again what it found."""
    _RESOLVED.clear()
    os.environ.pop(ANNOUNCED_ENV, None)


def announce(text: str, key: str | None = None) -> None:
    """One line on stderr (never stdout, which ``--json`` keeps for JSON), once per process tree: a
    worker process (teach, compare) that resolves the same path again stays quiet.  ``key`` (default:
    the text) names what was said."""
    said = os.environ.get(ANNOUNCED_ENV, "")
    tag = hashlib.sha1((key or text).encode()).hexdigest()[:12]
    if tag in said.split(","):
        return
    os.environ[ANNOUNCED_ENV] = f"{said},{tag}" if said else tag
    from rich.console import Console

    Console(stderr=True, soft_wrap=True).print(text, markup=False, highlight=False)


# -- building ---------------------------------------------------------------------------------------
@contextmanager
def _progress(description: str, total: int) -> Iterator[Callable[[int, str], None]]:
    """A live bar on a terminal; piped or logged, plain lines on stderr at every tenth of ``total`` (rich
    draws a non-terminal bar only when it ends, so a first use's minutes of building read as a hang)."""
    if not sys.stderr.isatty():
        print(f"{description}: 0/{total}", file=sys.stderr, flush=True)
        t0, done, shown = time.perf_counter(), 0, 0

        def say_tenth(n: int, info: str = "") -> None:
            nonlocal done, shown
            done += n
            if 10 * done // max(total, 1) > shown:
                shown = 10 * done // max(total, 1)
                extra = f", {info}" if info else ""
                line = f"{description}: {done}/{total} ({time.perf_counter() - t0:.0f} s{extra})"
                print(line, file=sys.stderr, flush=True)

        yield say_tenth
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    columns = [
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f}"),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    ]
    with Progress(*columns, console=Console(stderr=True)) as progress:
        task = progress.add_task(description, total=total, info="")

        def tick(n: int, info: str = "") -> None:
            progress.update(task, advance=n, info=info)

        yield tick


def propose_band(v_min: np.ndarray, v_max: np.ndarray, target: float) -> VoltageBand:
    """The band whose do-nothing violation rate is ``target`` %: half under-, half over-voltage steps.

    Quantiles of the per-step lowest and highest bus voltages, rounded outward to 0.001 pu (the rule of
    ``scripts/calibrate_voltage_bands.py``, which set the named grids' bands).
    """
    if not v_min.size:
        raise MagridInputError("calibration: do-nothing played no step on the training split")
    half = target / 200.0
    low = math.floor(float(np.quantile(v_min, half)) * 1000) / 1000
    high = math.ceil(float(np.quantile(v_max, 1 - half)) * 1000) / 1000
    if high <= low:
        high = low + 0.001
    return VoltageBand(low=low, high=high)


def violation_rate(v_min: np.ndarray, v_max: np.ndarray, band: VoltageBand) -> float:
    """Percent of steps with a bus outside ``band``."""
    return 100.0 * float(np.mean((v_min < band.low) | (v_max > band.high))) if v_min.size else 0.0


class _VoltageLog:
    """Per-step lowest and highest bus voltage of a do-nothing pass (an ``observe`` callback)."""

    def __init__(self, env: Any, tick: Callable[[int, str], None] | None = None) -> None:
        self.model = SafetyModel(env, default_voltage_band())
        self.v_min: list[float] = []
        self.v_max: list[float] = []
        self.tick = tick
        self.episodes = 0

    def __call__(self, obs: Any) -> None:
        if obs is None:
            self.episodes += 1
            if self.tick is not None:
                self.tick(1, f"{len(self.v_min)} steps")
            return
        v_pu, _ = self.model.bus_voltages_pu(obs)
        if v_pu.size:
            self.v_min.append(float(v_pu.min()))
            self.v_max.append(float(v_pu.max()))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.v_min), np.asarray(self.v_max)


def write_band(folder: Path, band: VoltageBand, info: dict[str, Any]) -> Path:
    path = folder / BAND_FILE
    atomic_write_text(
        path, yaml.safe_dump({"voltage_band": {"low": band.low, "high": band.high}, **info}, sort_keys=False)
    )
    return path


def read_band(folder: Path) -> VoltageBand:
    raw = load_yaml(folder / BAND_FILE)
    return validated(VoltageBand, raw.get("voltage_band", {}), f"{folder / BAND_FILE}")


def calibrate(
    grid: GridConfig, env: Any, settings: DatasetBuildConfig, chronics: list[str]
) -> tuple[VoltageBand, dict[str, Any]]:
    """A voltage band from do-nothing on (a sample of) the training split, and what it was made of.

    ``info`` also gives the violation rate of the grid's band in force (``current_band_violation_pct``).
    """
    t0 = time.time()
    sample = sampled_train(grid, chronics, settings.chronics)
    splits = sample.splits
    assert splits is not None
    with _progress("do-nothing on the training split", len(splits.train) * settings.seeds) as tick:
        log = _VoltageLog(env, tick)
        for spec, seed in training_episodes(sample, splits, settings.seeds):
            for obs in do_nothing_observations(env, spec, seed):
                log(obs)
            log(None)
    band, info = _band_info(log, settings, sample)
    info["current_band_violation_pct"] = round(violation_rate(*log.arrays(), grid.voltage_band), 2)
    info["seconds"] = round(time.time() - t0, 1)
    return band, info


def decide_reconnect(
    grid: GridConfig, env: Any, settings: DatasetBuildConfig, chronics: list[str]
) -> tuple[bool, dict[str, Any]]:
    """Whether safe mode should reconnect lines on this network, and the survivals that decided it.

    Every magrid agent and expert reconnects a disconnected line out of danger, as the L2RPN winners'
    safe mode does: on the named grids a line back in service adds capacity.  On some networks it does
    not: on ``l2rpn_idf_2023`` the reconnected grid cannot ride out the load peaks that the grid without
    the cut lines survives (docs/results/unseen-idf2023/).  So an unknown network plays both on (a
    sample of) its training split, at least ``settings.reconnect_episodes`` episodes with the same seeds
    for both: doing nothing, and doing nothing but safe mode's reconnection out of danger (checked by
    its simulation, :func:`~magrid.grid.screening.safe_reconnection`, exactly as the agents run it),
    and reconnects unless that shortens survival on average (a tie reconnects).  Until 2026-12-25 the
    classic reconnect agent, which reconnects unchecked and in danger too, played instead (on
    ``l2rpn_idf_2023``'s 8 decision episodes 222.4 steps, the checked rule 209.8, doing nothing 361.5:
    the same decision).  ``rule`` in the answer names the player, so a cache decided by the old one is
    decided again (seconds).
    """
    t0 = time.time()
    sample = sampled_train(grid, chronics, settings.chronics)
    splits = sample.splits
    assert splits is not None
    seeds = max(settings.seeds, math.ceil(settings.reconnect_episodes / len(splits.train)))
    survival: dict[str, list[int]] = {"do-nothing": [], "reconnect": []}
    label = "do-nothing and safe mode's reconnection on the training split"
    with _progress(label, 2 * len(splits.train) * seeds) as tick:
        for spec, seed in training_episodes(sample, splits, seeds):
            for agent, steps in survival.items():
                obs = reset_episode(env, spec, seed)
                survived, done = 0, False  # env.step calls, the game over's included (as evaluate)
                while not done:
                    action = None
                    if agent == "reconnect" and float(obs.rho.max()) < grid.danger_rho:
                        action = safe_reconnection(obs, env.action_space, grid.danger_rho)
                    obs, _, done, _ = env.step(action if action is not None else env.action_space({}))
                    survived += 1
                steps.append(survived)
                tick(1, f"{agent} {survived}")
    mean = {agent: float(np.mean(steps)) for agent, steps in survival.items()}
    reconnect = mean["reconnect"] >= mean["do-nothing"]
    return reconnect, {
        "rule": SAFE_MODE_RULE,
        "survival_reconnect": round(mean["reconnect"], 1),
        "survival_do_nothing": round(mean["do-nothing"], 1),
        "episodes": [s.label for s in splits.train],
        "seeds": seeds,
        "survival_steps": survival,
        "dataset": sample.dataset,
        "seconds": round(time.time() - t0, 1),
    }


def write_safe_mode(folder: Path, reconnect: bool, info: dict[str, Any]) -> Path:
    path = folder / SAFE_MODE_FILE
    atomic_write_text(path, yaml.safe_dump({"reconnect": reconnect, **info}, sort_keys=False))
    return path


def safe_mode_decided(folder: Path) -> bool:
    """Whether ``folder`` holds a safe-mode decision made by today's rule (:data:`SAFE_MODE_RULE`)."""
    path = folder / SAFE_MODE_FILE
    return path.exists() and load_yaml(path).get("rule") == SAFE_MODE_RULE


def read_safe_mode(folder: Path) -> bool:
    raw = load_yaml(folder / SAFE_MODE_FILE)
    value = raw.get("reconnect")
    if not isinstance(value, bool):
        raise MagridInputError(f"{folder / SAFE_MODE_FILE}: reconnect {value!r}: give true or false")
    return value


def _band_info(
    log: _VoltageLog, settings: DatasetBuildConfig, sample: GridConfig
) -> tuple[VoltageBand, dict[str, Any]]:
    v_min, v_max = log.arrays()
    band = propose_band(v_min, v_max, settings.target)
    splits = sample.splits
    assert splits is not None
    return band, {
        "target_pct": settings.target,
        "do_nothing_violation_pct": round(violation_rate(v_min, v_max, band), 2),
        "default_band_violation_pct": round(violation_rate(v_min, v_max, default_voltage_band()), 2),
        "steps": int(v_min.size),
        "episodes": [s.label for s in splits.train],
        "seeds": settings.seeds,
        "dataset": sample.dataset,
    }


def build_action_sets(
    grid: GridConfig,
    env: Any,
    settings: DatasetBuildConfig,
    chronics: list[str],
    observe: Callable[[Any], None] | None = None,
) -> Any:
    """Reduced action sets from stressed states of (a sample of) the training split, with progress bars."""
    t0 = time.time()
    full = ActionSets.enumerate_all(env, grid.name)
    sample = sampled_train(grid, chronics, settings.chronics)
    assert sample.splits is not None
    with _progress("do-nothing on the training split", len(sample.splits.train) * settings.seeds) as tick:

        def seen(obs: Any) -> None:
            if observe is not None:
                observe(obs)
            if obs is None:
                tick(1, "")

        states = find_stressed_states(sample, env, settings.states, settings.min_gap, settings.seeds, seen)
    big = {s: len(a.configs) for s, a in full.subs.items() if len(a.configs) > settings.keep_all_below}
    total = sum(big.values()) * len(states)
    with _progress(f"simulating candidates of {len(big)} large substations", total) as tick:
        start = time.time()
        done = [0]

        def step(sub_id: int, n: int) -> None:
            done[0] += n
            tick(n, f"{done[0] / max(time.time() - start, 1e-9):.0f} sims/s")

        reduced = reduce_action_sets(
            sample,
            full,
            states,
            keep_all_below=settings.keep_all_below,
            max_configs=settings.max_configs,
            workers=settings.workers,
            progress=step,
        )
    reduced.meta.update(
        {
            "dataset": grid.dataset,
            "fingerprint": grid.fingerprint,
            "all_configurations": full.total_configs,
            "seconds": round(time.time() - t0, 1),
            "simulations": total,
        }
    )
    return reduced


def build_assets(
    grid: GridConfig, env: Any, settings: DatasetBuildConfig, chronics: list[str]
) -> dict[str, Any]:
    """Action sets and voltage band of an unknown network, into its cache folder (one do-nothing pass)."""
    folder = assets_folder(grid)
    t0 = time.time()
    log = _VoltageLog(env)
    sets = build_action_sets(grid, env, settings, chronics, observe=log)
    sets.save(folder / ACTIONS_FILE)
    band, info = _band_info(log, settings, sampled_train(grid, chronics, settings.chronics))
    info["seconds"] = round(time.time() - t0, 1)
    write_band(folder, band, info)
    return {"actions": sets, "band": band, "band_info": info, "seconds": time.time() - t0, "folder": folder}


def split_from_env() -> str | None:
    """The split file set for this process (``--split`` sets ``$MAGRID_SPLIT`` so workers see it too)."""
    return os.environ.get(SPLIT_ENV) or None


def resolve_unbuilt(name_or_path: str, split: str | None = None) -> GridConfig:
    """As :func:`resolve_grid`, but an unknown network's missing cache stays missing.

    For the commands that build sets or bands themselves (``magrid actions build``, ``magrid calibrate``,
    ``scripts/build_action_sets.py``): a first-use build before their own would do the work twice.
    """
    path = Path(name_or_path).expanduser()
    if name_or_path in known_grids() or not _is_dataset_dir(path):
        return resolve_grid(name_or_path)  # a named grid, or the one-line error of a bad --env
    return resolve_dataset(path, name_or_path, split or split_from_env(), build=False)


def _is_dataset_dir(path: Path) -> bool:
    return path.is_dir() and (path / "config.py").is_file() and (path / "chronics").is_dir()


def _datasets_inside(path: Path) -> list[str]:
    """Dataset folders right inside ``path`` (NeurIPS 2020 track 2 ships ``x1`` and ``x2.5`` in one)."""
    try:
        return sorted(p.name for p in path.iterdir() if _is_dataset_dir(p))[:8] if path.is_dir() else []
    except OSError:
        return []


def resolve_grid(name_or_path: str, split: str | None = None) -> GridConfig:
    """A named grid, or the :class:`GridConfig` of a Grid2Op dataset directory.

    A directory's power network is fingerprinted (below): a named grid's network
    brings that grid's action sets, band and danger threshold, an unknown one gets sets and a band built
    once into the cache.  ``split`` (default ``$MAGRID_SPLIT``) is a split file for a directory.
    """
    grids = known_grids()
    if name_or_path in grids:
        return grids[name_or_path]
    path = Path(name_or_path).expanduser()
    if path.exists():
        if not _is_dataset_dir(path):
            inner = _datasets_inside(path)
            hint = f"; the datasets inside it: {', '.join(inner)}" if inner else ""
            raise MagridInputError(
                f"--env {name_or_path}: not a Grid2Op dataset "
                f"(a directory with config.py and chronics/){hint}"
            )
        return resolve_dataset(path, name_or_path, split or split_from_env())
    valid = ", ".join(grids)
    raise MagridInputError(f"--env {name_or_path}: unknown grid; valid: {valid}, or a Grid2Op dataset path")


def with_dataset(config: TrainConfig) -> TrainConfig:
    """``config`` with its :class:`~magrid.config.DatasetRecord` filled in when its grid is a dataset
    path, so that the run's ``config.yaml`` says which data and which network it used (the trainer
    calls this before it writes the file)."""
    if config.dataset is not None or config.grid in known_grids():
        return config
    record = dataset_record(resolve_grid(config.grid))
    return config if record is None else config.model_copy(update={"dataset": DatasetRecord(**record)})


def with_safe_mode(config: TrainConfig) -> TrainConfig:
    """``config`` with ``safe_reconnect`` set to its grid's ``reconnect`` where it is None, so that a
    run's ``config.yaml`` (and a teacher's card) says how its safe mode played, whatever a later
    rebuild of the network's cache decides."""
    if config.safe_reconnect is not None:
        return config
    return config.model_copy(update={"safe_reconnect": resolve_grid(config.grid).reconnect})
