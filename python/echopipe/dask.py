"""Surveys over a Dask cluster: the same rows as the serial :func:`echopipe.survey_rows`.

Each task simulates one survey (layout, seed), detects its echoes and localizes it, and returns
one plain row (no native objects cross the network), so a `dask.distributed` cluster — local,
or on SLURM through dask-jobqueue — gathers exactly what the serial loop makes:

>>> from dask.distributed import Client, LocalCluster
>>> client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
>>> rows = echopipe.dask.survey_rows(client, "networks/lab.toml", seeds=range(1, 9))   # a DataFrame

On SLURM: ``from dask_jobqueue import SLURMCluster; client = Client(SLURMCluster(cores=8,
memory="8GB")); client.cluster.scale(jobs=10)``, then the same call.
"""

from __future__ import annotations

from . import layout_text, survey_row


def survey_rows(client, network, seeds, algorithm: str = "echo-slam", priors: str = "start", **settings):
    """One row per seed, computed on ``client``'s workers, as a pandas DataFrame in seed order.

    ``network`` is a layout path or TOML text (sent as text, so workers need no shared disk);
    ``settings`` are ``[survey]`` settings, as for :func:`echopipe.simulate`.
    """
    import pandas as pd

    text = layout_text(network)
    futures = [client.submit(survey_row, text, seed, algorithm, priors, pure=True, **settings) for seed in seeds]
    return pd.DataFrame(client.gather(futures))
