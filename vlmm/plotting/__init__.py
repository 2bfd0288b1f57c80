"""Figures: the paper's figures drawn with matplotlib (:mod:`~vlmm.plotting.figures`),
and an off-screen pyvista humanoid for the motion capture (:mod:`~vlmm.plotting.humanoid`,
imported on its own, ``from vlmm.plotting import humanoid``, since it loads VTK).
"""
from .figures import (setup, save, save_table, save_text, memory_label, draw_automaton, memory_histogram,
                      silhouette, routine_timeline, block_extremes, shape_representation, routine_with_poses,
                      contour_strip, prediction_error, extrapolation, template_strip, key_poses,
                      draw_key_model, humanoid_strip, calibration)

__all__ = ['setup', 'save', 'save_table', 'save_text', 'memory_label', 'draw_automaton', 'memory_histogram',
           'silhouette', 'routine_timeline', 'block_extremes', 'shape_representation', 'routine_with_poses',
           'contour_strip', 'prediction_error', 'extrapolation', 'template_strip', 'key_poses',
           'draw_key_model', 'humanoid_strip', 'calibration']
