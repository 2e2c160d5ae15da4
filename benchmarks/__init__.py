"""The workbench's benchmarks: figures against peer libraries, measured in the same run.

A package run from the repository root (``python -m benchmarks.run``, ``make bench``); each
``bench_<topic>`` module exposes ``run() -> list[dict]``. It imports the workbench, never the tests.
"""
