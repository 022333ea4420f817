"""The parts of a saved agent that hold no code: the learner's tensors as safetensors, everything else as JSON,
the replay buffer as ``.npz`` arrays. Reading them never unpickles, so an agent file from anyone is safe to
load; the older SB3 layout (pickled) is told apart so that it can be refused."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from nogo.errors import NogoError

TENSORS_NAME = "learner.safetensors"
LEARNER_NAME = "learner.json"
FORMAT = 2
PICKLED_NAMES = ("data", "policy.pth")
"""Members of the older layout (SB3's own ``save``): ``data`` holds cloudpickled objects, ``*.pth`` pickles."""
COUNTERS = ("num_timesteps", "_n_updates", "_episode_num")
"""The learner's counters a resumed stage continues from."""
BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def is_pickled(path: Path) -> bool:
    """Whether ``path`` is an agent of the older, pickled layout (and not of this one)."""
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    return LEARNER_NAME not in names and any(n in names for n in PICKLED_NAMES)


def write_learner(model, z: zipfile.ZipFile) -> None:
    """Write ``model``'s networks, optimisers, tensors and counters into the open zip ``z``."""
    from safetensors.torch import save  # heavy and optional: only with a trained agent
    from stable_baselines3.common.save_util import recursive_getattr

    state_dicts, variables = model._get_torch_save_params()
    tensors: dict[str, Any] = {}
    learner = {"format": FORMAT, "counters": {k: int(getattr(model, k)) for k in COUNTERS},
               "state_dicts": {name: _split(recursive_getattr(model, name).state_dict(), name, tensors)
                               for name in state_dicts},
               "variables": {name: _split(recursive_getattr(model, name), name, tensors) for name in variables}}
    z.writestr(TENSORS_NAME, save(tensors))
    z.writestr(LEARNER_NAME, json.dumps(learner))


def read_learner(model, path: Path) -> None:
    """Set ``model``'s networks, optimisers, tensors and counters from the agent file ``path``."""
    from safetensors import SafetensorError
    from safetensors.torch import load
    from stable_baselines3.common.save_util import recursive_getattr

    try:
        with zipfile.ZipFile(path) as z:
            learner = json.loads(z.read(LEARNER_NAME).decode("utf-8"))
            tensors = load(z.read(TENSORS_NAME))
        if not isinstance(learner, dict) or learner.get("format") != FORMAT:
            raise ValueError(f"{LEARNER_NAME} is not of format {FORMAT}")
        model.set_parameters({name: _join(v, tensors) for name, v in learner["state_dicts"].items()},
                             exact_match=True, device="cpu")
        for name, v in learner["variables"].items():
            recursive_getattr(model, name).data.copy_(_join(v, tensors))
        for k in COUNTERS:
            setattr(model, k, int(learner["counters"][k]))
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError, AttributeError, RuntimeError, OSError,
            UnicodeDecodeError, SafetensorError) as exc:
        raise NogoError(f"{str(path)!r}: cannot load the networks ({type(exc).__name__}: {exc})") from None


def _split(obj, key: str, tensors: dict) -> Any:
    """``obj`` as JSON, each tensor replaced by its key in ``tensors`` (dict keys and tuples kept as such)."""
    import torch

    if isinstance(obj, torch.Tensor):
        tensors[key] = obj.detach().cpu().clone().contiguous()
        return {"tensor": key}
    if isinstance(obj, dict):
        return {"dict": [[k, _split(v, f"{key}/{k}", tensors)] for k, v in obj.items()]}
    if isinstance(obj, list | tuple):
        return {type(obj).__name__: [_split(v, f"{key}/{i}", tensors) for i, v in enumerate(obj)]}
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise NogoError(f"cannot save the learner's {key} ({type(obj).__name__})")


def _join(obj, tensors: dict) -> Any:
    if isinstance(obj, dict):
        (kind, value), = obj.items()
        if kind == "tensor":
            return tensors[value]
        if kind == "dict":
            return {k: _join(v, tensors) for k, v in value}
        if kind in ("list", "tuple"):
            items = [_join(v, tensors) for v in value]
            return items if kind == "list" else tuple(items)
        raise ValueError(f"unknown entry {kind!r}")
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise ValueError(f"unexpected {type(obj).__name__}")


def write_buffer(buffer, path: Path) -> None:
    """The filled part of an SB3 replay buffer as arrays (``np.load`` reads it without pickles)."""
    n = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: getattr(buffer, name)[:n] for name in BUFFER_ARRAYS}
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, pos=np.int64(buffer.pos), full=np.bool_(buffer.full), **arrays)
    tmp.replace(path)


def damaged_buffer(path: Path, exc: BaseException) -> NogoError:
    """The one error of a replay buffer that cannot be read, whatever its layout."""
    return NogoError(f"{str(path)!r}: the replay buffer is corrupt or cut short ({type(exc).__name__}); "
                     "remove it to resume without it")


def read_buffer(buffer, path: Path) -> None:
    """Fill ``buffer`` from :func:`write_buffer`'s file; one clear error for a damaged or mismatched one."""
    try:
        with np.load(path, allow_pickle=False) as data:
            pos, full = int(data["pos"]), bool(data["full"])
            arrays = {name: data[name] for name in BUFFER_ARRAYS}
        if not all(isinstance(a, np.ndarray) for a in arrays.values()):
            raise ValueError("a member is not an array")
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise damaged_buffer(path, exc) from None
    n = buffer.buffer_size if full else pos
    for name, a in arrays.items():
        into = getattr(buffer, name)
        if a.shape != (n, *into.shape[1:]) or not 0 <= pos < buffer.buffer_size:
            raise NogoError(f"{str(path)!r}: the replay buffer's {name} has shape {a.shape}, not the agent's "
                            f"({n}, {', '.join(map(str, into.shape[1:]))}); remove it to resume without it")
        into[:n] = a
    buffer.pos, buffer.full = pos, full
