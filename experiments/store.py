"""Results on disk: one ``.npz`` file per run, one ``manifest.json`` per directory.

Layout of a results directory OUT::

    OUT/manifest.json                 full ExperimentConfig + code version
    OUT/<agent>/run_<i>.npz           reward int8[steps], good, bad, resets, seed, seconds, frames, cpu_seconds, ...
    OUT/<agent>/run_<i>.agent.npz     the trained agent (only with --checkpoint; horde.checkpoint)

The idea: a run's file appears all at once or not at all (written to a temp
file in the same directory, then ``os.replace``), so a crash or Ctrl-C loses at
most the runs in flight, and "is this run done?" is answered by loading the
file, not by its existence.  Files are plain arrays, read with
``np.load(allow_pickle=False)``; the manifest is JSON.  A directory belongs to
one configuration: resuming it with different result-determining fields is
refused, naming the fields that differ; adding runs or agents is allowed.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from experiments.config import EXTENT_FIELDS, ExperimentConfig, diff_configs

MANIFEST = "manifest.json"
FORMAT_VERSION = 1
RUN_KEYS = ("reward", "good", "bad", "resets", "seed", "seconds", "run", "agent", "steps")
_RUN_RE = re.compile(r"^run_(0|[1-9]\d*)\.npz$")  # not run_01.npz: run_path never writes it


def run_path(out: str | Path, agent: str, run: int) -> Path:
    """``OUT/<agent>/run_<i>.npz``."""
    return Path(out) / agent / f"run_{run}.npz"


def agent_path(out: str | Path, agent: str, run: int) -> Path:
    """``OUT/<agent>/run_<i>.agent.npz`` (the checkpoint written with --checkpoint)."""
    return Path(out) / agent / f"run_{run}.agent.npz"


def snapshot_path(out: str | Path, agent: str, run: int) -> Path:
    """``OUT/<agent>/run_<i>.snapshot.pkl``: a long run's state part way (a PPO run's, written
    every few minutes while it learns and removed once its run file is written), from which
    the run resumes bit for bit after a crash or a stop."""
    return Path(out) / agent / f"run_{run}.snapshot.pkl"


def create_temp(directory: str | Path, prefix: str, suffix: str) -> tuple[int, Path]:
    """Create a new file ``directory/<prefix><random><suffix>``; return its open fd and path.

    Like ``tempfile.mkstemp``, but the file is created with mode 0o666 minus the
    process's umask, as ``open()`` creates files: mkstemp's 0o600 would survive the
    rename, and collaborators on a shared filesystem could not read the results.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        path = Path(directory) / f"{prefix}{secrets.token_hex(4)}{suffix}"
        try:
            return os.open(path, flags, 0o666), path
        except FileExistsError:
            continue
    raise FileExistsError(f"no unused temporary name {prefix}*{suffix} in {directory}")


@contextlib.contextmanager
def atomic_path(final: str | Path, suffix: str = ".npz") -> Iterator[Path]:
    """Yield a temp path next to ``final``; on success ``os.replace`` it onto ``final``.

    The temp name ends in ``suffix`` (some writers append ``.npz`` otherwise)
    and starts with a dot, so readers listing ``run_*.npz`` never see it.  The
    file's permissions follow the umask (:func:`create_temp`).
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_path = create_temp(final.parent, f".{final.name}.", ".tmp" + suffix)
    os.close(fd)  # the writer opens the path itself
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_run(out: str | Path, agent: str, run: int, *, reward: np.ndarray, good: int, bad: int,
              resets: int, seed: int, seconds: float, frames: int | None = None,
              cpu_seconds: float = float("nan")) -> Path:
    """Write one run's results atomically; returns the final path.

    ``frames``: game frames played (steps × frame_skip less early ends); files
    written before it existed lack it (then it is ``steps``: frame_skip was 1).
    ``cpu_seconds``: CPU time of the run (files written before it existed lack it: NaN).
    """
    reward = np.asarray(reward)
    if reward.dtype != np.int8 or reward.ndim != 1:
        raise ValueError(f"reward must be int8[steps], got {reward.dtype}{list(reward.shape)}")
    path = run_path(out, agent, run)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(
                fh, reward=reward, good=np.int64(good), bad=np.int64(bad), resets=np.int64(resets),
                seed=np.int64(seed), seconds=np.float64(seconds), cpu_seconds=np.float64(cpu_seconds),
                run=np.int64(run),
                agent=np.str_(agent), steps=np.int64(reward.shape[0]),
                format_version=np.int64(FORMAT_VERSION),
                **({} if frames is None else {"frames": np.int64(frames)}))
    return path


def load_run(path: str | Path, *, agent: str | None = None, run: int | None = None,
             seed: int | None = None) -> dict[str, Any]:
    """Load a run file (no pickle); scalars come back as Python numbers. Raises ValueError if unreadable.

    ``agent``, ``run``, ``seed``: what the file's path (``OUT/<agent>/run_<i>.npz``) and the
    experiment seed say it must hold; a file that contradicts any of them (a run file copied
    to another agent's folder or run index) is refused (:func:`check_identity`).
    """
    d = read_npz(path, RUN_KEYS, "missing arrays", keep_arrays=("reward",))
    check_identity(d, path, agent=agent, run=run, seed=seed)
    return d


def read_npz(path: str | Path, keys, missing_says: str, keep_arrays=()) -> dict[str, Any]:
    """A run file's arrays (no pickle), 0-d arrays as Python numbers except ``keep_arrays``;
    ValueError naming ``path`` when it is unreadable or lacks any of ``keys``."""
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in keys if k not in z.files]
            if missing:
                raise ValueError(f"{path}: {missing_says} {missing}")
            d = {k: z[k] for k in z.files}
    except (OSError, zipfile.BadZipFile, EOFError, KeyError) as exc:
        raise ValueError(f"{path}: unreadable run file ({exc})") from None
    for k, v in list(d.items()):
        if k not in keep_arrays and v.ndim == 0:
            d[k] = v.item()
    return d


def check_identity(d: Mapping[str, Any], path: str | Path, *, agent: str | None = None,
                   run: int | None = None, seed: int | None = None) -> None:
    """Raise ValueError naming ``path`` and both values if the loaded run ``d`` is not the run
    its path says (agent folder, run index) or lacks the seed it must have (``seed``)."""
    wrong = []
    if agent is not None and d["agent"] != agent:
        wrong.append(f"agent {d['agent']!r} in the file, {agent!r} by its folder")
    if run is not None and int(d["run"]) != int(run):
        wrong.append(f"run index {d['run']} in the file, {run} by its name")
    if seed is not None and int(d["seed"]) != int(seed):
        a = agent if agent is not None else d["agent"]
        i = run if run is not None else d["run"]
        wrong.append(f"seed {d['seed']} in the file, {seed} = run_seed(experiment seed, {a!r}, {i}) "
                     f"by the manifest")
    if wrong:
        raise ValueError(f"{path} is not the run its path says ({'; '.join(wrong)}): it was copied or "
                         f"renamed from another run; move it back or delete it (`horde run` then re-runs it)")


def run_complete(out: str | Path, agent: str, run: int, steps: int, checkpoint: bool = False,
                 seed: int | None = None) -> bool:
    """True iff the run's file loads, has ``steps`` rewards, and (with checkpoint) its agent file exists.

    A file shorter (or longer) than ``steps`` is not complete, so `horde run` does the run
    again.  A file whose agent, run index or seed (``seed``: the one it must have)
    contradicts its path raises ValueError (:func:`check_identity`): it is neither taken
    as done nor overwritten.
    """
    path = run_path(out, agent, run)
    if not path.is_file():
        return False
    try:
        d = load_run(path)
    except ValueError:
        return False
    check_identity(d, path, agent=agent, run=run, seed=seed)
    if d["reward"].shape != (steps,) or d["reward"].dtype != np.int8:
        return False
    if checkpoint:
        ap = agent_path(out, agent, run)
        if not ap.is_file():
            return False
        try:
            with np.load(ap, allow_pickle=False) as z:
                z.files  # noqa: B018 - opening the zip directory is the check
        except (OSError, zipfile.BadZipFile, ValueError):
            return False
    return True


def check_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """``path`` as a Path, or ValueError if it (or a folder above it) is a file: a results
    directory must be a new or an existing directory."""
    path = Path(path)
    for p in (path, *path.parents):
        if p.exists():
            if not p.is_dir():
                where = "" if p == path else f" ({p} is a file)"
                raise ValueError(f"{flag} {path}: not a directory{where}; give a new directory or an existing "
                                 f"results directory")
            break
    return path


def require_dir(path: str | Path, holds: str) -> Path:
    """``path`` as a Path, or ValueError unless it is an existing directory (one that ``holds``)."""
    path = Path(path)
    if not path.is_dir():
        what = "a file" if path.exists() else "no such directory"
        raise ValueError(f"{path}: {what}; give a directory with {holds}")
    return path


def check_out_file(path: str | Path, flag: str = "--output") -> Path:
    """``path`` as a Path for a report to be written to, or ValueError if it is a directory
    or a folder above it is a file; missing folders above it are made."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{flag} {path}: a directory; give a file name, e.g. {path / 'report.md'}")
    for q in path.parents:
        if q.exists():
            if not q.is_dir():
                raise ValueError(f"{flag} {path}: {q} is a file, not a folder; give a path in a directory")
            break
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def list_runs(out: str | Path, agent: str) -> list[int]:
    """Indices of the run files present for ``agent``, sorted (no loading)."""
    d = Path(out) / agent
    if not d.is_dir():
        return []
    return sorted(int(m.group(1)) for p in d.iterdir() if (m := _RUN_RE.match(p.name)))


def count_runs(out: str | Path) -> int:
    """Run files (``<agent>/run_<i>.npz``) under ``out`` at any depth (a sweep's or ablation's points too)."""
    return sum(1 for p in Path(out).rglob("run_*.npz") if _RUN_RE.match(p.name))


def list_agents(out: str | Path) -> list[str]:
    """Agents with at least one run file, in manifest order first, then by name."""
    out = Path(out)
    present = [p.name for p in out.iterdir() if p.is_dir() and list_runs(out, p.name)] if out.is_dir() else []
    order = []
    try:
        order = list(read_manifest(out)["config"]["agents"])
    except (ValueError, KeyError):
        pass
    return [a for a in order if a in present] + sorted(a for a in present if a not in order)


def load_agent(out: str | Path, agent: str, warn=None) -> dict[str, Any]:
    """All runs of one agent stacked: ``reward`` int8[R, T] and per-run vectors (good, bad, ...).

    Every file must be the run its path names (agent, run index and, with a manifest, the
    seed ``run_seed(S, agent, i)``); one that is not raises ValueError.  Runs whose length
    differs from the manifest's ``steps`` (without a manifest: from the most common length)
    are left out, each named in a warning line (``warn(line)``, default: printed to standard
    error); ``left_out`` lists them as ``[(path, length)]``.
    """
    runs = list_runs(out, agent)
    if not runs:
        raise ValueError(f"no runs of agent {agent!r} in {out}")
    try:
        config = read_manifest(out).get("config", {})
    except ValueError:
        config = {}
    from experiments.seeds import run_seed

    s = config.get("seed")
    loaded = [load_run(run_path(out, agent, i), agent=agent, run=i,
                       seed=None if s is None else run_seed(int(s), agent, i)) for i in runs]
    lengths = [d["reward"].shape[0] for d in loaded]
    steps = int(config["steps"]) if "steps" in config else max(set(lengths), key=lengths.count)
    whose = "the manifest says" if "steps" in config else "the other runs have"
    left_out = [(run_path(out, agent, i), n) for i, n in zip(runs, lengths) if n != steps]
    warn = warn or (lambda line: print(line, file=sys.stderr))
    for path, n in left_out:
        warn(f"horde: warning: {path} holds {n:,} rewards, {whose} {steps:,} steps: left out "
             f"(an incomplete run; the same `horde run` command runs it again)")
    loaded = [d for d in loaded if d["reward"].shape[0] == steps]
    if not loaded:
        raise ValueError(f"no complete run of agent {agent!r} in {out}: none of its {len(runs)} run "
                         f"files holds {steps:,} rewards")
    res: dict[str, Any] = {"reward": np.stack([d["reward"] for d in loaded])}
    for k in ("run", "good", "bad", "resets", "seed", "seconds"):
        res[k] = np.array([d[k] for d in loaded])
    res["cpu_seconds"] = np.array([d.get("cpu_seconds", np.nan) for d in loaded], dtype=np.float64)
    res["left_out"] = left_out
    return res


# --------------------------------------------------------------------------- manifest
def code_version() -> dict[str, Any]:
    """Package version plus, when run from a git checkout, the commit and whether it is dirty."""
    from importlib import metadata

    try:
        version = metadata.version("neorl-horde")
    except metadata.PackageNotFoundError:  # pragma: no cover
        version = "unknown"
    info: dict[str, Any] = {"package": version}
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                                text=True, timeout=5)
        if commit.returncode == 0:
            info["git_commit"] = commit.stdout.strip()
            status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                    cwd=here, capture_output=True, text=True, timeout=5)
            info["git_dirty"] = bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):  # pragma: no cover - no git
        pass
    return info


def read_json(path: str | Path, missing: str) -> dict[str, Any]:
    """A JSON file; ValueError with ``missing`` if it is absent, or saying it is not JSON."""
    p = Path(path)
    try:
        return json.loads(p.read_text())
    except FileNotFoundError:
        raise ValueError(missing) from None
    except NotADirectoryError:  # a file where the directory should be
        raise ValueError(f"{missing}; {p.parent} is a file") from None
    except IsADirectoryError:
        raise ValueError(f"{p} is a directory, not a JSON file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p} is not valid JSON: {exc}") from None


def read_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of a results directory. Raises ValueError if absent or not JSON."""
    return read_json(Path(out) / MANIFEST, f"{out} has no {MANIFEST}: not a results directory")


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    with atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")


def prepare_dir(out: str | Path, cfg: ExperimentConfig) -> dict[str, Any]:
    """Create or reopen OUT for ``cfg``; write the manifest; return it.

    Refuses (ValueError) a directory whose manifest has different
    result-determining fields, or that holds run files but no manifest.  The
    manifest's extent (agents, runs) becomes the union of old and new.  Stale
    temp files of killed writers are removed.
    """
    out = Path(out)
    new = cfg.to_dict()
    version = code_version()
    if (out / MANIFEST).exists():
        old = read_manifest(out)
        old_cfg = old.get("config", {})
        diffs = diff_configs(old_cfg, new)
        if diffs:
            raise ValueError(
                f"{out} holds results of a different configuration; fields that differ "
                f"(directory -> requested): {'; '.join(diffs)}. Use another --out or remove the directory.")
        agents = list(old_cfg.get("agents", [])) + [a for a in cfg.agents if a not in old_cfg.get("agents", [])]
        merged = dict(new, agents=agents, runs=max(int(old_cfg.get("runs", 0)), cfg.runs),
                      name=old_cfg.get("name", cfg.name))
        history = old.get("code_versions", [])
        if version not in history:
            history.append(version)
        manifest = dict(old, config=merged, code_version=version, code_versions=history)
    else:
        if out.is_dir() and any(list_runs(out, p.name) for p in out.iterdir() if p.is_dir()):
            raise ValueError(f"{out} holds run files but no {MANIFEST}: refusing to mix results; "
                             f"use another --out")
        manifest = {"format_version": FORMAT_VERSION, "config": new, "code_version": version,
                    "code_versions": [version],
                    "layout": "OUT/<agent>/run_<i>.npz (reward int8[steps], good, bad, resets, "
                              "seed, seconds); OUT/<agent>/run_<i>.agent.npz with --checkpoint"}
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(out)
    _write_json(out / MANIFEST, manifest)
    return manifest


def remove_stale_temps(out: str | Path) -> int:
    """Delete the temp files that killed writers left in OUT's agent folders; return how many.

    Only safe when no writer is alive (before a batch starts, or after its
    local Ray instance has been shut down): a live writer's temp file would go too.
    """
    n = 0
    out = Path(out)
    if not out.is_dir():
        return 0
    for d in out.iterdir():
        if d.is_dir():
            # ours: .run_<i>.npz.<rand>.tmp.npz; horde.checkpoint's: run_<i>.agent.npz.<rand>.tmp
            for tmp in [*d.glob(".run_*.tmp*"), *d.glob("run_*.agent.npz.*.tmp")]:
                tmp.unlink(missing_ok=True)
                n += 1
    return n


def manifest_config(out: str | Path) -> ExperimentConfig:
    """The ExperimentConfig recorded in OUT's manifest (a field it lacks: its default, or the
    value ``experiments.config.MISSING_MEANS`` names for results written before it existed)."""
    from experiments.config import MISSING_MEANS, from_dict

    cfg = dict(MISSING_MEANS, **read_manifest(out)["config"])
    return from_dict({k: v for k, v in cfg.items() if k in ExperimentConfig.__dataclass_fields__})


__all__ = ["run_path", "agent_path", "snapshot_path", "create_temp", "atomic_path", "write_run", "load_run", "run_complete",
           "list_runs", "count_runs", "list_agents", "load_agent", "check_identity", "check_out_dir",
           "check_out_file", "require_dir", "code_version", "read_manifest", "prepare_dir",
           "remove_stale_temps",
           "manifest_config", "MANIFEST", "EXTENT_FIELDS"]
