# Dask settings for the sweeps (pbd_grasp.learning.cluster). env.sh exports DASK_CONFIG=<this folder>, so the client,
# a LocalCluster (`--scheduler local:N`, which also applies this file itself) and every `dask scheduler` /
# `dask worker` started inside env.sh read them on top of Dask's defaults.
#
# A sweep's task is CPU-bound Python (a 1 kHz controller loop around MuJoCo) in the worker's one task
# thread, and every background job of the worker takes the GIL from it. Measured on 2 busy cores, ten 5-s
# dynamic grasps run three times: a worker with Dask's defaults spent 15-20 % more CPU than the same calls in
# a plain process, the statistical profiler (every 10 ms) most of it; with the settings below about 2 %.
distributed:
  worker:
    profile:
      enabled: false          # no statistical profiling of the task thread (the dashboard's profile page)
    memory:
      monitor-interval: 1s    # memory checks (default 100 ms); the sweeps hold a few MB per worker
  admin:
    tick:
      interval: 1s            # event-loop health check (default 20 ms)
    system-monitor:
      interval: 5s            # CPU/memory/network samples for the dashboard (default 500 ms)
