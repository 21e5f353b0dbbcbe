"""Running many runs at once, and getting the machine ready for them.

- :mod:`~snake_mj.parallel.executor` chooses an executor (``local`` or ``ray``) and maps runs over it:
  :mod:`~snake_mj.parallel.local` (a process pool) and :mod:`~snake_mj.parallel.ray_executor` (Ray
  tasks, the only ray import);
- :mod:`~snake_mj.parallel.precompile` fills numba's cache (``snake-mj compile``) by composing
  two-step runs in a process pool;
- :mod:`~snake_mj.parallel.progress` is the progress bar of a batch of runs.

This package imports none of its modules.
"""
