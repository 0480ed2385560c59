"""Watches a run's file as the README says: opens it once with h5py in SWMR mode and
refreshes /series/time, printing its length each time it changes, until it has not
changed for two seconds (or a minute has passed).

    python3 tests/data/watch_series.py RUN.h5

Run by tests/watch.rs while the run writes the file.
"""

import sys
import time

import h5py

with h5py.File(sys.argv[1], "r", swmr=True) as f:
    rows = f["series/time"]
    start = last_change = time.monotonic()
    seen = None
    while time.monotonic() - last_change < 2 and time.monotonic() - start < 60:
        rows.refresh()
        n = rows.shape[0]
        if n != seen:
            print(n, flush=True)
            seen, last_change = n, time.monotonic()
        time.sleep(0.05)
