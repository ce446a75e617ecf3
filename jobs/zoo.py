"""rl-zoo3's hyperparameter files (``hyperparams/<algo>.yml``, keyed by env id), read as rl-zoo3 reads them."""

from __future__ import annotations

import inspect
from pathlib import Path

import yaml

__all__ = ["ENV_ID", "ZOO_KEYS", "algo_kwargs", "conf_file", "env_wrapper", "normalize_kwargs", "read_hyperparams"]

ENV_ID = "NicoShake-v1"  # the env the main job trains
# rl-zoo3's keys, not the algorithm's
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "env_kwargs", "normalize", "env_wrapper")


def conf_file(algo: str, folder: str | Path = "hyperparams") -> Path | None:
    """``<folder>/<algo>.yml`` (PPO's for the PPO variants), relative to where the job runs; None if absent."""
    folder = Path(folder)
    for name in (algo, "ppo") if algo in ("recurrent-ppo", "maskable-ppo") else (algo,):
        path = folder / f"{name.replace('-', '_')}.yml"
        if path.is_file():
            return path
    return None


def read_hyperparams(path: str | Path | None, env_id: str = ENV_ID) -> dict:
    """The ``env_id`` entry of an rl-zoo3 yml file; none for None."""
    if path is None:
        return {}
    entries = yaml.safe_load(Path(path).read_text()) or {}
    if env_id not in entries:
        raise ValueError(f"{path} has no {env_id!r} entry (it holds {list(entries)})")
    return dict(entries[env_id])


def _schedule(value):
    """rl-zoo3's ``lin_3e-4``: a linear schedule from 3e-4 to 0."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress: progress * start
    return value


def _expression(value):
    """rl-zoo3 writes dicts as Python expressions (``"dict(net_arch=[64])"``): evaluated with dict() only."""
    return eval(value, {"__builtins__": {}, "dict": dict}) if isinstance(value, str) else value


def algo_kwargs(algo: str, params: dict) -> dict:
    """The keyword arguments of ``algo`` (see ``policies.ALGOS``) from rl-zoo3 hyperparameters; a key it does not
    take is an error."""
    from policies.learned import algo_class

    accepted = set(inspect.signature(algo_class(algo)).parameters) - {"policy", "env", "seed"}
    if unknown := sorted(set(params) - accepted - set(ZOO_KEYS)):
        raise ValueError(f"hyperparameters {unknown} are not arguments of {algo} (nor rl-zoo3's {list(ZOO_KEYS)})")
    kwargs = {k: _schedule(v) for k, v in params.items() if k in accepted}
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = _expression(kwargs["policy_kwargs"])
    return kwargs


def normalize_kwargs(params: dict) -> dict | None:
    """rl-zoo3's ``normalize``: ``true`` or a dict of VecNormalize arguments; None when absent or false."""
    value = _expression(params.get("normalize", False))
    if value is False:
        return None
    return {} if value is True else dict(value)


def env_wrapper(params: dict):
    """rl-zoo3's ``env_wrapper``: ``module.Class``, or a list of them, each a name or ``{name: kwargs}``, applied in
    order; a function of the env that wraps it (for ``make_vec_env``'s ``wrapper_class``), None when absent."""
    import importlib

    entries = params.get("env_wrapper")
    if entries is None:
        return None
    wrappers = []
    for entry in entries if isinstance(entries, list) else [entries]:
        name, kwargs = next(iter(entry.items())) if isinstance(entry, dict) else (entry, {})
        module, _, cls = name.rpartition(".")
        try:
            wrappers.append((getattr(importlib.import_module(module), cls), kwargs or {}))
        except (ImportError, AttributeError, ValueError) as exc:
            raise ValueError(f"env_wrapper {name!r}: not a class this job can import ({exc})") from None

    def wrap(env):
        for cls, kwargs in wrappers:
            env = cls(env, **kwargs)
        return env

    return wrap
