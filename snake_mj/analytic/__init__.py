"""Analytic reference models of the book, in numpy (book ch. 1 and ch. 6)."""

from snake_mj.analytic.channel import ChannelModel
from snake_mj.analytic.constraint import ConstraintTerms, Serpenoid, body_shape_torque, constraint_terms
from snake_mj.analytic.operators import Operators, operators
from snake_mj.analytic.planar import PlanarModel

__all__ = [
    "ChannelModel",
    "ConstraintTerms",
    "Operators",
    "PlanarModel",
    "Serpenoid",
    "body_shape_torque",
    "constraint_terms",
    "operators",
]
