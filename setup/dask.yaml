# Dask settings of the rig's environment: every dask scheduler, worker and client started inside it
# (`scripts/freefall exec dask ...`, `freefall sweep --scheduler ...`) reads them. setup/setup.sh links this file
# into the venv (.venv/etc/dask/), the lowest place Dask looks: a user's ~/.config/dask and DASK_* variables
# still override each of them.
#
# Why: an idle loopback cluster of a scheduler and two workers took 12-14 % of a core with Dask's defaults and
# 2-4 % with these, CPU a sweep's cases then have on a 2-core machine (where medians of five sweeps gave Dask
# 0.82-0.99 of the local throughput before, 1.01-1.08 after).
distributed:
  worker:
    profile:
      # The statistical profiler samples each worker's threads every 10 ms for the dashboard's Profile page;
      # set true to see it there.
      enabled: false
  admin:
    tick:
      # How often the event loop checks it is not blocked (warns after `limit`); default 20 ms.
      interval: 200ms
    system-monitor:
      # CPU, memory and network samples for the dashboard; default 500 ms.
      interval: 2s
