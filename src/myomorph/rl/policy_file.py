"""The weights-only policy file of an MPO run (``policy.pt``): safe to open when shared.

It holds tensors and a JSON header only (env id and kwargs, agent config, observation and
action sizes, action bounds, the observation normaliser's scalars), written with
``torch.save`` and read back with ``torch.load(weights_only=True)``, which refuses any pickled
object other than tensors and plain containers: opening a policy file someone sent you runs
no code. Full checkpoints (``checkpoint.pkl``) stay pickles, for resuming your own runs.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from myomorph.rundir import store

POLICY = "policy.pt"
"""The policy file's name in a run directory (the latest policy, written with each checkpoint)."""

BEST_POLICY = "policy_best.pt"
"""The best policy's file in a run directory: the policy of the epoch with the highest mean test
return so far (its header's ``trained`` says which epoch), written whenever an epoch beats it."""

FORMAT = "myomorph-policy-1"


class PolicyFileError(ValueError):
    """A policy file that is missing, refused (not weights-only) or not a myomorph policy."""


def save_policy_file(path: str | Path, agent: Any, settings: dict, spaces: dict, trained: dict | None = None) -> None:
    """Write ``agent``'s networks and observation normaliser as a weights-only policy file;
    ``trained`` (JSON-able, e.g. the epoch, step and test return of a best policy) goes into
    the header as ``trained``."""
    tensors = {f"model.{k}": v.detach().cpu() for k, v in agent.model.state_dict().items()}
    normalizer = {}
    for key, value in agent.obs_normalizer.state_dict().items():
        if isinstance(value, np.ndarray):
            tensors[f"obs_normalizer.{key}"] = torch.from_numpy(np.array(value))
        else:
            normalizer[key] = value.item() if isinstance(value, np.generic) else value
    header = dict(
        settings=settings,
        obs_dim=int(spaces["obs_dim"]),
        act_dim=int(spaces["act_dim"]),
        action_low=np.asarray(spaces["action_low"], np.float64).tolist(),
        action_high=np.asarray(spaces["action_high"], np.float64).tolist(),
        obs_normalizer=normalizer,
        **({"trained": trained} if trained is not None else {}),
    )
    buffer = io.BytesIO()
    torch.save({"format": FORMAT, "header": json.dumps(store.to_jsonable(header)), "tensors": tensors}, buffer)
    store.atomic_write_bytes(Path(path), buffer.getvalue())


def read_policy_file(path: str | Path) -> tuple[dict, dict[str, torch.Tensor], dict[str, Any]]:
    """``(header, model state dict, observation normaliser state)`` of a policy file.

    Raises:
        PolicyFileError: no such file, a file that is not weights-only (refused unread:
            e.g. a crafted pickle), or not a myomorph policy file.
    """
    path = Path(path)
    if not path.is_file():
        if path.name == BEST_POLICY:
            raise PolicyFileError(
                f"no best policy {path}: the run was trained before the trainer kept one, or has not"
                f" finished an epoch with a test return yet; its latest policy is {POLICY}"
            )
        raise PolicyFileError(f"no policy file {path} (every MPO run writes one with its checkpoints)")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - refused or unreadable: never unpickled freely
        first = " ".join(str(exc).split())[:300]
        raise PolicyFileError(
            f"{path}: refused, not a weights-only policy file ({type(exc).__name__}: {first})"
        ) from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise PolicyFileError(f"{path}: not a myomorph policy file")
    header = json.loads(data["header"])
    tensors = data["tensors"]
    model = {k[len("model.") :]: v for k, v in tensors.items() if k.startswith("model.")}
    normalizer = dict(header["obs_normalizer"])
    for key, value in tensors.items():
        if key.startswith("obs_normalizer."):
            normalizer[key[len("obs_normalizer.") :]] = value.numpy()
    return header, model, normalizer
