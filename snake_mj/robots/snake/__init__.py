"""The snake, the book's main robot, as two robot kinds that share its chain and its parameters:

- :mod:`snake_mj.robots.snake.scenario`: what a snake scenario says (the robot, the channel, the
  gait, the friction schedule, the initial state, the true and the nominal robot), and the task,
  controller context and scene both kinds build from it;
- :mod:`snake_mj.robots.snake.planar`: the spec of ``"planar"`` (flat ground, book ch. 1-5);
- :mod:`snake_mj.robots.snake.channel`: the spec of ``"channel"`` (between walls, book ch. 6).

The models, plants and tasks themselves are :mod:`snake_mj.analytic`, :mod:`snake_mj.plant` and
:mod:`snake_mj.task`. This package imports none of its modules.
"""
