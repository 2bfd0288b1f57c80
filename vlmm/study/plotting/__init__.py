"""Figures: the paper's figures drawn with matplotlib (:mod:`~vlmm.study.plotting.figures`),
and an off-screen pyvista humanoid for the motion capture (:mod:`~vlmm.study.plotting.humanoid`,
imported on its own, ``from vlmm.study.plotting import humanoid``, since it loads VTK).
"""
from .figures import (
                      block_extremes,
                      calibration,
                      contour_strip,
                      draw_automaton,
                      draw_key_model,
                      extrapolation,
                      humanoid_strip,
                      key_poses,
                      memory_histogram,
                      memory_label,
                      prediction_error,
                      routine_timeline,
                      routine_with_poses,
                      save,
                      save_table,
                      save_text,
                      setup,
                      shape_representation,
                      silhouette,
                      template_strip,
)

__all__ = ['setup', 'save', 'save_table', 'save_text', 'memory_label', 'draw_automaton', 'memory_histogram',
           'silhouette', 'routine_timeline', 'block_extremes', 'shape_representation', 'routine_with_poses',
           'contour_strip', 'prediction_error', 'extrapolation', 'template_strip', 'key_poses',
           'draw_key_model', 'humanoid_strip', 'calibration']
