"""Preload of the rig's Dask workers: ``dask worker ADDRESS ... --preload freefall_studies.worker``.

A worker process then loads the model's compiled kernels as it starts, before it joins, instead of in its
first sweep's first task: there importing and loading them took ~0.9 s of the sweep's wall time on each worker.
"""

from __future__ import annotations

from typing import Any

from freefall_sim.model.extension import warm_up


def dask_setup(worker: object) -> None:
    """Dask's preload hook, called once in each worker process as it starts."""
    warm_up()


def model_loaded() -> bool:
    """Whether this process has the model's compiled integrator loaded: on a cluster, ``client.run(model_loaded)``
    tells for every worker whether its preload ran."""
    from freefall_sim.model.radau import radau_advance

    dispatcher: Any = radau_advance  # a numba dispatcher: its compiled (or loaded) signatures
    return bool(dispatcher.overloads)
