"""``skyform.montecarlo``: the rows of ``samples.csv`` from Python, flown on local threads
or as Ray tasks on a cluster.

Every sample is drawn and flown by the core, from its own ChaCha stream of (seed, i), so
the rows do not depend on threads, on how the samples are split into tasks, or on a task
being retried after its worker died: they equal ``skyform montecarlo`` with the same
scenario, samples and seed (tests/python/test_ray.py).
"""

from __future__ import annotations

from typing import Any, Optional, Union

from . import _skyform

Rows = list[dict[str, Any]]


def montecarlo(
    scenario: "_skyform.Scenario",
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    backend: str = "local",
    address: Optional[str] = None,
    variant: Optional[str] = None,
    threads: Optional[int] = None,
    tasks: Optional[int] = None,
    dataframe: bool = False,
) -> Union[Rows, dict[str, Rows], Any]:
    """Flies ``samples`` random samples of ``scenario`` (``None``: its ``[montecarlo]``
    table's ``samples`` and ``seed``) and returns the rows of ``samples.csv``: a list of
    dicts (keys: the file's columns; empty cells are ``None``), sorted by sample.

    With several variants (every one flies the same draws) the result is a dict
    variant → rows, unless ``variant`` picks one. ``dataframe=True`` gives pandas
    DataFrames instead.

    ``backend="local"``: all cores of this machine (``threads`` to limit them).
    ``backend="ray"``: the samples are split into ``tasks`` Ray tasks (default four per
    CPU of the cluster); ``ray.init(address=address)`` is called unless Ray is already
    initialised (``address=None`` starts or joins a local cluster, ``"auto"`` an existing
    one, ``"ray://head:10001"`` a remote one). Ray retries a task whose worker dies.

    Raises ``ScenarioError`` with ``skyform montecarlo``'s message for an invalid scenario,
    ``[montecarlo]`` table or drawn sample.
    """
    for name, v in (("samples", samples), ("seed", seed)):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 0):
            raise ValueError(f"{name}={v!r}: allowed a non-negative integer or None")
    seed_, n, variants = _skyform.montecarlo_plan(scenario, samples, seed)
    names = [v[0] for v in variants]
    if variant is not None and variant not in names:
        raise KeyError(f"no variant {variant!r}: the scenario's variants are {names}")
    if backend == "local":
        per_variant = _skyform.montecarlo_rows(scenario, list(range(n)), n, seed_, threads)
    elif backend == "ray":
        per_variant = _ray_rows(scenario, n, seed_, address, tasks, len(names))
    else:
        raise ValueError(f"backend={backend!r}: allowed \"local\" or \"ray\"")
    out = dict(zip(names, per_variant))
    if dataframe:
        import pandas as pd

        out = {k: pd.DataFrame(rows, columns=cols) for (k, cols), rows in zip(variants, per_variant)}
    if variant is not None:
        return out[variant]
    if len(names) == 1:
        return out[names[0]]
    return out


def _shard(scenario, indices, samples, seed):
    """One Ray task: the rows of ``indices``, on one thread (Ray schedules the CPUs)."""
    return _skyform.montecarlo_rows(scenario, indices, samples, seed, 1)


def _ray_rows(scenario, n, seed, address, tasks, nvariants):
    try:
        import ray
    except ImportError as e:  # pragma: no cover - said to the user
        raise ImportError("backend=\"ray\" needs ray (pip install ray)") from e
    if not ray.is_initialized():
        ray.init(address=address)
    if tasks is None:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        tasks = max(1, 4 * cpus)
    if isinstance(tasks, bool) or not isinstance(tasks, int) or tasks < 1:
        raise ValueError(f"tasks={tasks!r}: allowed an integer >= 1")
    tasks = min(tasks, max(n, 1))
    remote = ray.remote(num_cpus=1, max_retries=5)(_shard)
    ref = ray.put(scenario)
    # shard k of m holds samples k, k + m, ... (the command line's --shard k/m)
    shards = [list(range(k, n, tasks)) for k in range(tasks)]
    results = ray.get([remote.remote(ref, s, n, seed) for s in shards if s])
    merged = None
    for part in results:
        if merged is None:
            merged = [list(v) for v in part]
        else:
            for acc, rows in zip(merged, part):
                acc.extend(rows)
    merged = merged or [[] for _ in range(nvariants)]
    return [sorted(rows, key=lambda r: r["sample"]) for rows in merged]
