"""The studies: each composes ordinary runs (:func:`snake_mj.api.simulate`, the executors of
:mod:`snake_mj.parallel`) and writes what it measured as JSON, Markdown and figures.

- :mod:`~snake_mj.experiments.study` runs a book chapter's study file and decides its claims by the
  rules of :mod:`~snake_mj.experiments.claims`;
- :mod:`~snake_mj.experiments.leaderboard` scores every controller on the versioned benchmark tasks
  (:mod:`~snake_mj.experiments.tasks`) with :mod:`~snake_mj.experiments.score`;
- :mod:`~snake_mj.experiments.tune` tunes a controller's gains on a task (its search space
  :mod:`~snake_mj.experiments.search_space`, its outputs :mod:`~snake_mj.experiments.tune_output`);
- :mod:`~snake_mj.experiments.sweep` runs a grid of keys, seeds and engines, resumable;
- :mod:`~snake_mj.experiments.crosscheck` runs MuJoCo against the analytic model under matched
  assumptions; :mod:`~snake_mj.experiments.bench` times a control step against its floor;
  :mod:`~snake_mj.experiments.compare` overlays run folders.

This package imports none of its modules.
"""
