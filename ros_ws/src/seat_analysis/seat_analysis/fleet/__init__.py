"""A fleet's bags on Dask (`analyze_fleet`): one analyze_bag analysis per bag, a table
(fleet.parquet), a report with exposure and drift per vehicle. docs/fleet.md.

Modules: ``discover`` (bags, vehicle rules), ``per_bag`` (one bag -> one row, on a worker),
``engine`` (dask.distributed: embedded LocalCluster or a scheduler), ``table`` (pyarrow),
``drift``, ``report`` (Markdown), ``plots`` (PNG), ``cli``.
"""
