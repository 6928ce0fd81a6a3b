"""The run-directory service: one directory per run, written the same way by every learner.

    run_in_dir(run_dir, record, fn)  lock, config.json, versions.json, events.jsonl, result.json
    RunContext                       what ``fn`` gets: seeds, metrics.csv rows, checkpoints
    seed_sequence(root_seed, stream) the one seed scheme (named, int or tuple streams)
    store                            file primitives (atomic_write_bytes/json, lock, status)

The sweep runner (``myomorph.experiments``), ``myomorph train`` and
``myomorph.rl.train(out_dir=...)`` all write through it. This package imports no learner.
"""

from . import store
from .context import RunContext, seed_sequence
from .run import RunLocked, run_in_dir, write_record

__all__ = ["RunContext", "RunLocked", "run_in_dir", "seed_sequence", "store", "write_record"]
