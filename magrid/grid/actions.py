"""Per-substation action sets: what each substation agent may do, as text and as Grid2Op actions.

Each controllable substation ``s`` owns an action set: index 0 is *keep* (change nothing), index
``k >= 1`` sets every element of ``s`` to the busbars of configuration ``configs[k - 1]`` (busbar 1 or 2
per element, in Grid2Op's topology-vector order).  Configurations are stored up to the busbar swap
(first element on busbar 1), as Grid2Op enumerates them.

The LLM's answer format ``{line_id : new_bus_id}`` (paper Fig. prompt-template) moves one *end* of a
line.  Which end (PAPER-NOTES item 5): the end that lies in a substation of ``focus`` (the crucial
substations the prompt listed); when both or neither end lie there, the origin end (Grid2Op's
``line_or``).  ``new_bus_id`` 0 is busbar 1 and 1 is busbar 2.  :meth:`ActionSets.from_changes` maps a
set of such changes to the action index of each substation they touch, or says why it cannot.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from magrid.errors import MagridInputError
from magrid.io import atomic_path

DATA_DIR = Path(__file__).resolve().parents[1] / "data"
FORMAT_VERSION = 1
KEEP = 0

_KINDS = ("load", "gen", "line_or", "line_ex", "storage")


@dataclass(frozen=True)
class Element:
    """One element connected to a substation."""

    kind: str  # load | gen | line_or | line_ex | storage
    index: int  # id of the load / gen / line / storage

    @property
    def is_line(self) -> bool:
        return self.kind in ("line_or", "line_ex")

    def __str__(self) -> str:
        if self.is_line:
            return f"line {self.index} ({self.kind[-2:]})"
        return f"{self.kind} {self.index}"


@dataclass
class SubstationActions:
    """The action set of one substation."""

    sub_id: int
    elements: list[Element]
    configs: np.ndarray  # (n_configs, n_elements) int8 in {1, 2}
    start: int  # first position of the substation in the topology vector

    @property
    def size(self) -> int:
        """Number of actions, ``keep`` included."""
        return 1 + len(self.configs)

    def config(self, index: int) -> np.ndarray:
        if not 1 <= index < self.size:
            raise IndexError(f"sub {self.sub_id}: action {index} outside 1..{self.size - 1}")
        return self.configs[index - 1]

    def describe(self, index: int) -> str:
        """A readable description of action ``index``."""
        if index == KEEP:
            return f"sub {self.sub_id}: keep"
        config = self.config(index)
        moved = [str(e) for e, b in zip(self.elements, config, strict=True) if b == 2]
        if not moved:
            return f"sub {self.sub_id}: all elements on busbar 1 (reference topology)"
        return f"sub {self.sub_id}: busbar 2 <- {', '.join(moved)}; the rest on busbar 1"

    def find(self, target: np.ndarray, known: np.ndarray) -> int | None:
        """Index of the configuration equal to ``target`` on ``known`` positions (up to the swap)."""
        if not known.any():
            return None
        rows = self.configs[:, known]
        goal = target[known]
        for candidate in (goal, 3 - goal):
            hit = np.flatnonzero((rows == candidate).all(axis=1))
            if hit.size:
                return int(hit[0]) + 1
        return None


@dataclass(frozen=True)
class Legality:
    legal: bool
    reason: str = ""


@dataclass(frozen=True)
class MappedChanges:
    """Per-substation actions from ``{line: bus}`` changes, and the changes that could not map."""

    actions: dict[int, int]  # sub_id -> action index
    dropped: dict[int, str] = field(default_factory=dict)  # line id -> reason


class ActionSets:
    """All substations' action sets for one grid, with text <-> action mappings and legality."""

    def __init__(
        self,
        grid_name: str,
        subs: dict[int, SubstationActions],
        env_cls: Any,
        meta: dict[str, Any] | None = None,
    ) -> None:
        self.grid_name = grid_name
        self.subs = dict(sorted(subs.items()))
        self.meta = meta or {}
        cls = env_cls
        self.n_line = int(cls.n_line)
        self.dim_topo = int(cls.dim_topo)
        self.line_or_sub = np.asarray(cls.line_or_to_subid)
        self.line_ex_sub = np.asarray(cls.line_ex_to_subid)
        self.line_or_pos = np.asarray(cls.line_or_pos_topo_vect)
        self.line_ex_pos = np.asarray(cls.line_ex_pos_topo_vect)
        self.env_cls = cls
        # legal_masks' cache: (sub_id, its elements' buses, in cooldown, allow_unchanged) -> mask
        self._mask_cache: dict[tuple[int, bytes, bool, bool], np.ndarray] = {}

    # -- construction ------------------------------------------------------------------------------
    @staticmethod
    def substation_elements(env_cls: Any, sub_id: int) -> tuple[list[Element], int]:
        """Elements of ``sub_id`` in topology-vector order, and its first position."""
        types = np.asarray(env_cls.grid_objects_types)  # cols: sub, load, gen, line_or, line_ex, storage
        start = int(np.sum(np.asarray(env_cls.sub_info)[:sub_id]))
        count = int(env_cls.sub_info[sub_id])
        elements = []
        for row in types[start : start + count]:
            kind = next(k for k, v in zip(_KINDS, row[1:], strict=True) if v >= 0)
            elements.append(Element(kind, int(row[1 + _KINDS.index(kind)])))
        return elements, start

    @classmethod
    def enumerate_all(cls, env: Any, grid_name: str) -> ActionSets:
        """Every unitary set-bus configuration Grid2Op lists, per substation (no reduction)."""
        env_cls = type(env)
        subs = {}
        for sub_id in range(env_cls.n_sub):
            acts = env.action_space.get_all_unitary_topologies_set(env.action_space, sub_id=sub_id)
            if not acts:
                continue
            elements, start = cls.substation_elements(env_cls, sub_id)
            n = len(elements)
            configs = np.stack([a.set_bus[start : start + n] for a in acts]).astype(np.int8)
            subs[sub_id] = SubstationActions(sub_id, elements, configs, start)
        return cls(grid_name, subs, env_cls, {"reduced": {}})

    # -- sizes -------------------------------------------------------------------------------------
    @property
    def sub_ids(self) -> list[int]:
        return list(self.subs)

    def size(self, sub_id: int) -> int:
        return self.subs[sub_id].size

    @property
    def total_configs(self) -> int:
        return sum(len(s.configs) for s in self.subs.values())

    # -- to grid2op --------------------------------------------------------------------------------
    def set_bus_vector(self, sub_id: int, index: int, obs: Any | None = None) -> np.ndarray:
        """Busbar vector of the substation for action ``index`` (0 = leave that element alone).

        Ends of disconnected lines are left alone: setting their bus would reconnect the line, which is
        a line-status change with its own cooldown, not a topology choice.
        """
        sub = self.subs[sub_id]
        vector = sub.config(index).astype(np.int32).copy()
        if obs is not None:
            current = np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)])
            vector[current < 0] = 0
        return vector

    def to_action(self, action_space: Any, sub_id: int, index: int, obs: Any | None = None) -> Any:
        """The Grid2Op action for ``index`` of substation ``sub_id`` (keep -> do nothing)."""
        if index == KEEP:
            return action_space({})
        vector = self.set_bus_vector(sub_id, index, obs)
        return action_space({"set_bus": {"substations_id": [(sub_id, vector)]}})

    def describe(self, sub_id: int, index: int) -> str:
        return self.subs[sub_id].describe(index)

    # -- legality ----------------------------------------------------------------------------------
    @staticmethod
    def _stranded_busbar(sub: SubstationActions, connected: np.ndarray, configs: np.ndarray) -> np.ndarray:
        """Per configuration, the busbar (1 or 2) left with connected elements but no connected line; else 0.

        Such a busbar strands a load, generator or storage unit: Grid2Op would end the episode.
        """
        is_line = np.array([e.is_line for e in sub.elements])
        stranded = np.zeros(len(configs), dtype=np.int8)
        for busbar in (2, 1):  # busbar 1 reported when both are
            on_bus = (configs == busbar) & connected
            stranded[on_bus.any(axis=1) & ~(on_bus & is_line).any(axis=1)] = busbar
        return stranded

    def _connected(self, obs: Any, sub: SubstationActions) -> np.ndarray:
        return np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)]) > 0

    def legality(self, obs: Any, sub_id: int, index: int) -> Legality:
        """Whether action ``index`` of ``sub_id`` is legal in ``obs``, and why not.

        Checks what Grid2Op would refuse or what would end the episode at once: the substation's
        cooldown, and a busbar left with a load, generator or storage unit but no connected line
        (an isolated injection).  The limit on substations changed per step is the coordinator's.
        """
        if index == KEEP:
            return Legality(True)
        if sub_id not in self.subs or not 0 <= index < self.subs[sub_id].size:
            return Legality(False, f"no action {index} at sub {sub_id}")
        sub = self.subs[sub_id]
        cooldown = int(obs.time_before_cooldown_sub[sub_id])
        if cooldown > 0:
            return Legality(False, f"sub {sub_id} in cooldown for {cooldown} steps")
        busbar = int(self._stranded_busbar(sub, self._connected(obs, sub), sub.config(index)[None])[0])
        if busbar:
            return Legality(False, f"sub {sub_id}: busbar {busbar} would hold no connected line")
        if self.unchanged_configs(obs, sub, sub.config(index)[None])[0]:
            return Legality(False, f"sub {sub_id}: configuration {index} is the current topology (use keep)")
        return Legality(True)

    @staticmethod
    def unchanged_configs(obs: Any, sub: SubstationActions, configs: np.ndarray) -> np.ndarray:
        """Per configuration, whether it equals the substation's current topology (up to the swap).

        Such a "change" changes nothing but would spend the substation's cooldown and look like a
        decision in the logs, so it is masked: "change" always means a change.
        """
        part = np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)])
        free = part <= 0  # disconnected elements are left where they are
        same = ((configs == part) | free).all(axis=1)
        swapped = ((3 - configs == part) | free).all(axis=1)
        return same | swapped

    def is_unchanged(self, obs: Any, sub_id: int, index: int) -> bool:
        """Whether action ``index`` of ``sub_id`` is the configuration the substation is in now."""
        if index == KEEP:
            return False
        sub = self.subs[sub_id]
        return bool(self.unchanged_configs(obs, sub, sub.config(index)[None])[0])

    def unchanged_mask(self, obs: Any, sub_id: int) -> np.ndarray:
        """Per action of ``sub_id`` (keep False), whether it is the configuration the substation is in
        now: what the strict mask refuses and ``noop_configs: keep`` maps to keep."""
        sub = self.subs[sub_id]
        return np.concatenate([[False], self.unchanged_configs(obs, sub, sub.configs)])

    def legal_mask(self, obs: Any, sub_id: int, allow_unchanged: bool = False) -> np.ndarray:
        """Boolean mask over the substation's actions (keep always legal), the rule of :meth:`legality`;
        ``allow_unchanged`` leaves the configuration equal to the current topology legal (a run's
        ``noop_configs: allow`` or ``keep``, the action space before no-op masking)."""
        sub = self.subs[sub_id]
        mask = np.zeros(sub.size, dtype=bool)
        mask[KEEP] = True
        if int(obs.time_before_cooldown_sub[sub_id]) == 0:
            mask[1:] = self._stranded_busbar(sub, self._connected(obs, sub), sub.configs) == 0
            if not allow_unchanged:
                mask &= ~self.unchanged_mask(obs, sub_id)
        return mask

    def legal_masks(
        self, obs: Any, allow_unchanged: bool = False, sub_ids: Iterable[int] | None = None
    ) -> dict[int, np.ndarray]:
        """:meth:`legal_mask` of every substation (or of ``sub_ids``), read-only arrays cached by all a
        mask depends on: the substation's elements' buses (which are connected, and the current
        topology, which the strict mask refuses as a no-op change), whether it is in cooldown, and
        ``allow_unchanged``.  Most steps change none of them, so a decision, a training step and the
        experts' candidate lists read the masks instead of recomputing them (1.3 ms a decision on
        ieee36-neurips).  The key holds every element's busbar, not only which are connected: a mask
        keyed by less returned the previous topology's mask after a change (docs/results/maskfix-ieee36/)."""
        buses = np.asarray(obs.topo_vect, dtype=np.int8)  # -1 disconnected, else the busbar
        cooling = np.asarray(obs.time_before_cooldown_sub) > 0
        masks = {}
        for sub_id in self.subs if sub_ids is None else sub_ids:
            sub = self.subs[sub_id]
            key = (
                sub_id,
                buses[sub.start : sub.start + len(sub.elements)].tobytes(),
                bool(cooling[sub_id]),
                allow_unchanged,
            )
            mask = self._mask_cache.get(key)
            if mask is None:
                mask = self.legal_mask(obs, sub_id, allow_unchanged)
                mask.flags.writeable = False  # shared by every caller
                self._mask_cache[key] = mask
            masks[sub_id] = mask
        return masks

    # -- text <-> actions --------------------------------------------------------------------------
    def line_end(self, line_id: int, focus: set[int] | None = None) -> tuple[int, int]:
        """(substation, topology position) of the end of ``line_id`` that a change moves."""
        or_sub, ex_sub = int(self.line_or_sub[line_id]), int(self.line_ex_sub[line_id])
        if focus and ex_sub in focus and or_sub not in focus:
            return ex_sub, int(self.line_ex_pos[line_id])
        return or_sub, int(self.line_or_pos[line_id])

    def from_changes(
        self, changes: Mapping[int, int], obs: Any, focus: set[int] | None = None
    ) -> MappedChanges:
        """Map ``{line_id: new_bus_id}`` (bus 0 or 1) to one action per touched substation.

        Each change moves one line end (see the module docstring); the changes of one substation are
        applied together to its current topology, and the result is looked up in its action set.
        A change that cannot be mapped is dropped with its reason.
        """
        dropped: dict[int, str] = {}
        per_sub: dict[int, dict[int, int]] = {}
        for line_id, bus in changes.items():
            if not 0 <= int(line_id) < self.n_line:
                dropped[int(line_id)] = f"line {line_id} does not exist (0..{self.n_line - 1})"
                continue
            if bus not in (0, 1):
                dropped[int(line_id)] = f"bus {bus} for line {line_id} is not 0 or 1"
                continue
            sub_id, pos = self.line_end(int(line_id), focus)
            if sub_id not in self.subs:
                dropped[int(line_id)] = f"sub {sub_id} (end of line {line_id}) has no agent"
                continue
            if int(obs.topo_vect[pos]) < 0:
                dropped[int(line_id)] = f"line {line_id} is disconnected"
                continue
            per_sub.setdefault(sub_id, {})[pos] = int(bus) + 1
        actions: dict[int, int] = {}
        for sub_id, moves in per_sub.items():
            sub = self.subs[sub_id]
            current = np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)]).astype(np.int8)
            target = current.copy()
            for pos, busbar in moves.items():
                target[pos - sub.start] = busbar
            index = sub.find(target, target > 0)
            if index is None:
                reason = f"the resulting topology of sub {sub_id} is not in its action set"
                for pos in moves:
                    line_id = self._line_at(pos)
                    dropped[line_id] = reason
            else:
                actions[sub_id] = index
        return MappedChanges(actions, dropped)

    def _line_at(self, pos: int) -> int:
        hit = np.flatnonzero(self.line_or_pos == pos)
        return int(hit[0]) if hit.size else int(np.flatnonzero(self.line_ex_pos == pos)[0])

    def to_changes(self, sub_id: int, index: int, obs: Any) -> dict[int, int]:
        """The ``{line_id: new_bus_id}`` changes that action ``index`` makes to ``obs``'s topology."""
        if index == KEEP:
            return {}
        sub = self.subs[sub_id]
        current = np.asarray(obs.topo_vect[sub.start : sub.start + len(sub.elements)])
        target = sub.config(index)
        # a configuration is defined up to the busbar swap: prefer the orientation that leaves loads and
        # generators where they are (the one line changes can express), then the one moving fewer elements
        connected = current > 0
        injections = connected & np.array([not e.is_line for e in sub.elements])

        def cost(candidate: np.ndarray) -> tuple[int, int]:
            return (
                int(np.sum(candidate[injections] != current[injections])),
                int(np.sum(candidate[connected] != current[connected])),
            )

        if cost(3 - target) < cost(target):
            target = 3 - target
        changes = {}
        for element, cur, new in zip(sub.elements, current, target, strict=True):
            if element.is_line and cur > 0 and cur != new:
                changes[element.index] = int(new) - 1
        return changes

    # -- persistence -------------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write the sets as one ``.npz`` (atomic: written next to it, then renamed)."""
        path = Path(path)
        arrays = {f"sub_{s}": a.configs for s, a in self.subs.items()}
        header = {
            "format": FORMAT_VERSION,
            "grid": self.grid_name,
            "dim_topo": self.dim_topo,
            "n_line": self.n_line,
            "sub_ids": self.sub_ids,
            "meta": self.meta,
        }
        with atomic_path(path) as tmp:
            np.savez_compressed(
                tmp, header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8), **arrays
            )
        return path

    @classmethod
    def load(cls, path: str | Path, env: Any) -> ActionSets:
        """Load sets saved by :meth:`save`, checking them against ``env``'s grid."""
        path = Path(path)
        env_cls = type(env)
        what = f"action-set file {path}"
        try:
            with np.load(path, allow_pickle=False) as data:
                header = json.loads(bytes(data["header"]).decode())
                raw = {int(k[4:]): np.asarray(data[k]) for k in data.files if k.startswith("sub_")}
        except FileNotFoundError:
            raise MagridInputError(f"{what}: does not exist") from None
        except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, UnicodeDecodeError):
            raise MagridInputError(
                f"{what}: corrupt or not written by magrid (rebuild it with scripts/build_action_sets.py)"
            ) from None
        if header.get("format") != FORMAT_VERSION or header.get("dim_topo") != int(env_cls.dim_topo):
            raise MagridInputError(
                f"{what}: made for another grid or format (dim_topo "
                f"{header.get('dim_topo')} vs {int(env_cls.dim_topo)})"
            )
        subs = {}
        for sub_id, configs in raw.items():
            elements, start = cls.substation_elements(env_cls, sub_id)
            if configs.ndim != 2 or configs.shape[1] != len(elements) or not np.isin(configs, (1, 2)).all():
                raise MagridInputError(f"{what}: sub {sub_id} configurations do not fit the grid")
            subs[sub_id] = SubstationActions(sub_id, elements, configs.astype(np.int8), start)
        return cls(header["grid"], subs, env_cls, header.get("meta", {}))


def shipped_path(key: str) -> Path:
    """The file of action-set ``key``: a shipped grid's name, or a file path (a dataset's built sets)."""
    if key.endswith(".npz"):
        return Path(key)
    return DATA_DIR / f"actions_{key}.npz"


def load_action_sets(env: Any, grid_name: str, path: str | Path | None = None) -> ActionSets:
    """The action sets of a grid: ``path`` if given, else the shipped file, else all configurations.

    A dataset path resolves to a named grid's key or to the file of sets built for it in the cache
    (:mod:`magrid.grid.datasets`), so every configuration is the fallback only for a key with no file.
    """
    if path is not None:
        return ActionSets.load(path, env)
    shipped = shipped_path(grid_name)
    if shipped.exists():
        return ActionSets.load(shipped, env)
    return ActionSets.enumerate_all(env, grid_name)
