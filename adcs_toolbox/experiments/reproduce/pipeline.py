"""Running the steps in order, caching their results, and recording a manifest."""

from __future__ import annotations

import hashlib
import json
import platform
import time
from collections.abc import Callable
from importlib import metadata
from os import PathLike
from pathlib import Path
from typing import Any

from adcs_toolbox.core.io import write_text_atomic
from adcs_toolbox.errors import ADCSError
from adcs_toolbox.experiments.reproduce import steps
from adcs_toolbox.experiments.reproduce.config import ReproConfig
from adcs_toolbox.experiments.reproduce.report import write_report

__all__ = ["STEPS", "OUTPUTS", "reproduce", "StepFailed"]

STEPS: tuple = (
    ("tune", steps.tune),
    ("controller_data", steps.controller_data),
    ("train_controller", steps.train_controller),
    ("train_observer", steps.train_observer),
    ("train_integrated", steps.train_integrated),
    ("evaluate", steps.evaluate),
    ("pwpf", steps.pwpf),
    ("monte_carlo", steps.monte_carlo),
    ("tradeoff", steps.tradeoff),
)
# the files each step writes: their content hashes are kept in its marker and checked before reuse
OUTPUTS: dict = {
    "tune": ("gains.json", "gains.report.json"),
    "controller_data": ("pid_data.npz",),
    "train_controller": ("anfis_controller.npz",),
    "train_observer": ("anfis_observer.npz",),
    "train_integrated": ("anfis_integrated.npz",),
    "evaluate": ("evaluation.json", "evaluation_series.npz"),
    "pwpf": ("pwpf.json", "pwpf_series.npz"),
    "monte_carlo": ("monte_carlo.csv",),
    "tradeoff": ("tradeoff.csv",),
}
_PACKAGES = (
    "adcs_toolbox",
    "numpy",
    "scipy",
    "control",
    "casadi",
    "filterpy",
    "scikit-learn",
    "ppigrf",
    "pandas",
    "matplotlib",
)


class StepFailed(ADCSError, RuntimeError):
    """A pipeline step raised; the earlier steps' results stay in place."""


def _fingerprint(cfg: ReproConfig) -> str:
    return hashlib.sha256(json.dumps(cfg.to_dict(), sort_keys=True, default=str).encode()).hexdigest()[:16]


def _hashes(out: Path, name: str) -> dict:
    """SHA-256 of each output file of a step (``None`` for a missing one)."""
    found = {}
    for file in OUTPUTS.get(name, ()):
        path = out / file
        found[file] = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
    return found


def _reusable(cached: dict | None, fingerprint: str, out: Path, name: str, log: Callable[[str], None]) -> bool:
    """A marker of this configuration whose output files are all present and unchanged."""
    if not cached or cached.get("fingerprint") != fingerprint:
        return False
    recorded = cached.get("outputs")
    if not isinstance(recorded, dict):
        log(f"[{name}] cached result has no content hashes: recomputing")
        return False
    bad = [f for f, h in _hashes(out, name).items() if h is None or recorded.get(f) != h]
    if bad:
        log(f"[{name}] cached output {', '.join(bad)} missing or changed since computed: recomputing")
        return False
    return True


def _versions() -> dict:
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _read_mark(mark: Path) -> dict | None:
    """A step marker, or ``None`` if it cannot be read (then the step is recomputed)."""
    try:
        data = json.loads(mark.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def reproduce(
    out_dir: str | PathLike,
    cfg: ReproConfig | None = None,
    *,
    force: bool = False,
    progress: bool = True,
    log: Callable[[str], None] = print,
) -> dict:
    """Run (or resume) the whole reproduction into ``out_dir`` and write ``REPORT.md``.

    A step whose marker ``out_dir/.steps/<name>.json`` carries the same configuration
    fingerprint and whose output files still have the content hashes recorded there is
    reused unless ``force``; a changed configuration, or a missing or damaged output
    (said in the log), reruns that step and everything after it.
    A failing step raises :class:`StepFailed` naming it; the earlier steps stay cached, so
    the next call resumes there.

    Parameters
    ----------
    out_dir : path-like
        The reproduction folder (created).
    cfg : ReproConfig, optional
        The settings (default: the full preset, ``ReproConfig()``).
    force : bool, keyword-only
        Recompute every step.
    progress : bool, keyword-only
        Show progress bars.
    log : callable, keyword-only
        Receives one line per step event (default ``print``).

    Returns
    -------
    dict
        The manifest (configuration, fingerprint, seeds, versions, per-step wall time and
        result summaries).
    """
    cfg = ReproConfig() if cfg is None else cfg
    out = Path(out_dir)
    marks = out / ".steps"
    marks.mkdir(parents=True, exist_ok=True)
    fingerprint = _fingerprint(cfg)
    manifest: dict[str, Any] = {
        "configuration": cfg.to_dict(),
        "fingerprint": fingerprint,
        "seed": cfg.seed,
        "versions": _versions(),
        "machine": f"{platform.machine()}, {platform.system()}",
        "steps": {},
    }
    invalid = force
    for name, func in STEPS:
        mark = marks / f"{name}.json"
        cached = None if invalid or not mark.exists() else _read_mark(mark)
        if _reusable(cached, fingerprint, out, name, log):
            assert cached is not None
            manifest["steps"][name] = {**cached, "cached": True}
            log(f"[{name}] cached ({cached['wall_time_s']:.1f} s when computed)")
            continue
        invalid = True  # everything after a recomputed step is recomputed too
        log(f"[{name}] running ...")
        start = time.perf_counter()
        try:
            summary = func(cfg, out, progress)
        except Exception as exc:
            manifest["steps"][name] = {"failed": f"{type(exc).__name__}: {exc}"}
            write_text_atomic(out / "manifest.json", json.dumps(manifest, indent=2, default=str) + "\n")
            raise StepFailed(f"step {name!r} failed: {type(exc).__name__}: {exc}") from exc
        record = {
            "fingerprint": fingerprint,
            "wall_time_s": time.perf_counter() - start,
            "summary": summary,
            "outputs": _hashes(out, name),
        }
        write_text_atomic(mark, json.dumps(record, indent=2, default=str) + "\n")
        manifest["steps"][name] = {**record, "cached": False}
        log(f"[{name}] done in {record['wall_time_s']:.1f} s")
    write_report(out, cfg, manifest)
    write_text_atomic(out / "manifest.json", json.dumps(manifest, indent=2, default=str) + "\n")
    log(f"wrote {out / 'REPORT.md'}")
    return manifest
