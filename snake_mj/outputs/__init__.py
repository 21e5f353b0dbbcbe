"""A run's outputs, written and read back from its run folder.

- :mod:`~snake_mj.outputs.runfolder` writes a run folder (``metrics.json``, ``timeseries.npz``,
  ``scenario.toml``, figures, ``run.rrd``) and reads one back;
- :mod:`~snake_mj.outputs.metrics` computes the metrics of a finished run;
- :mod:`~snake_mj.outputs.figures` draws the book-style figures (the only matplotlib import);
- :mod:`~snake_mj.outputs.rerun_log` writes the rerun recording (the only rerun import);
- :mod:`~snake_mj.outputs.render` renders the off-screen (EGL) video;
- :mod:`~snake_mj.outputs.provenance` records where a result came from (commit, machine, command).

This package imports none of its modules.
"""
