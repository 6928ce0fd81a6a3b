"""Archive the finished runs of a results root in git, so that a later session resumes there.

A study at the ``medium`` budget takes more hours than one working session has, and a session
keeps nothing outside the repository. ``ledger/<budget>/`` is a ``myomorph reproduce --out``
root kept under version control: this script stages (``git add -f``; the folder is ignored
otherwise) what a later ``myomorph reproduce --out ledger/<budget>`` needs to skip the finished
runs and to report them, and nothing else:

* each sweep's ``spec.toml``, ``sweep.json`` and ``events.jsonl``;
* every file of each finished run (one with ``result.json``), except its lock and phase
  checkpoints; an MPO training keeps its checkpoint without the replay buffer (the agent alone,
  a few MB: see ``myomorph.rl.trainer.drop_replay``), which lets another sweep adopt the training
  and evaluate it; other learners' checkpoints are left out (a finished run never reads them).

Unfinished and failed runs are left out: the next session computes them again.

    python scripts/ledger.py ledger/medium            # slim and stage; then git commit
    python scripts/ledger.py ledger/medium --dry-run  # list what would be staged
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from myomorph.rl.trainer import drop_replay, training_agent
from myomorph.rundir import store
from myomorph.rundir.context import read_checkpoint

SWEEP_FILES = ("spec.toml", "sweep.json", store.EVENTS)


def archived_files(root: Path, slim: bool) -> list[Path]:
    """The files of ``root`` to keep (see the module docstring); slims MPO checkpoints if ``slim``."""
    files: list[Path] = []
    for sweep in sorted(p for p in root.iterdir() if (p / "sweep.json").exists()):
        files += [sweep / name for name in SWEEP_FILES if (sweep / name).exists()]
        for run_dir in sorted(p for p in sweep.iterdir() if (p / store.CONFIG).exists()):
            if not store.has_result(run_dir):
                continue
            for path in sorted(p for p in run_dir.rglob("*") if p.is_file()):
                name = path.name
                if name == store.LOCK or name.endswith(store.PHASE_CHECKPOINT_SUFFIX):
                    continue
                if name == store.CHECKPOINT and not _keeps_checkpoint(run_dir, slim):
                    continue
                files.append(path)
    return files


def _keeps_checkpoint(run_dir: Path, slim: bool) -> bool:
    """Whether a finished run's checkpoint is an MPO training's (the agent, which adoption
    resumes to evaluate); slimmed here if ``slim`` (one read of the file either way)."""
    if not slim:
        return training_agent(read_checkpoint(run_dir / store.CHECKPOINT)["state"]) is not None
    try:
        drop_replay(run_dir)
    except ValueError:  # another learner's checkpoint (the run is finished: archived_files checked)
        return False
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("root", type=Path, help="a myomorph reproduce --out directory inside the repository")
    parser.add_argument("--dry-run", action="store_true", help="list the files; change and stage nothing")
    args = parser.parse_args(argv)
    if not args.root.is_dir():
        parser.error(f"{args.root}: no such directory")
    files = archived_files(args.root, slim=not args.dry_run)
    size = sum(p.stat().st_size for p in files)
    runs = {p.parent for p in files if p.name == store.RESULT}
    if args.dry_run:
        print("\n".join(map(str, files)))
    else:
        for start in range(0, len(files), 500):
            subprocess.run(["git", "add", "-f", "--", *map(str, files[start : start + 500])], check=True)
    print(f"{len(runs)} finished runs, {len(files)} files, {size / 2**20:.1f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
