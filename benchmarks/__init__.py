"""Speed and throughput benchmarks of segway-gym, side by side with Gymnasium's classic environments.

Run from the repository root (this folder is not installed with the package)::

    python -m benchmarks            # full run, about 2-3 minutes; writes BENCHMARKS.md
    python -m benchmarks --quick    # a smoke run of every measurement (seconds)

Everything is measured in one process, interleaved, so that the ratios compare like with like even
though absolute times on shared machines drift. These are benchmarks, not timed tests.
"""
