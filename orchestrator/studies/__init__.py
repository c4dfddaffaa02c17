"""The paper's studies as resumable sweeps of independent cases run on Dask.

``engine`` expands a study into cases, runs them (local cluster or an existing scheduler), keeps one
result file per case and aggregates one table per study; the other modules are the studies.
"""
