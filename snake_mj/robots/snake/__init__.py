"""The snake, the book's main robot, as two robot kinds that share its chain and its parameters.

- :mod:`~snake_mj.robots.snake.scenario`: what a snake scenario says (the robot, the channel, the
  gait, the friction schedule, the initial state, the true and the nominal robot), and the task,
  controller context and scene both kinds build from it; :mod:`~snake_mj.robots.snake.checks` the
  value checks of its tables;
- :mod:`~snake_mj.robots.snake.planar`: the spec of ``"planar"`` (flat ground, book ch. 1-5);
- :mod:`~snake_mj.robots.snake.channel`: the spec of ``"channel"`` (between walls, book ch. 6);
- :mod:`~snake_mj.robots.snake.task`: its tasks (heading and speed tracking; the channel metrics);
- :mod:`~snake_mj.robots.snake.plant`: its plants (the analytic models by RK4, the MuJoCo snake);
- :mod:`~snake_mj.robots.snake.mjcf`: its MJCF models (planar, channel), built in code;
- :mod:`~snake_mj.robots.snake.contact_fit`: the Hertz wall law fitted to MuJoCo's contact.

Its analytic model is the book's library :mod:`snake_mj.analytic` (what its controllers take their
nominal model from); its parameter tables are :mod:`snake_mj.params`. This package imports none of
its modules.
"""
