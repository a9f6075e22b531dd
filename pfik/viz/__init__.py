"""Matplotlib drawings of scenes, arms, free space, particles and plans.

Every drawing function takes a matplotlib ``Axes`` (``ax``) and returns the
artists it added, so figures can be composed and toggled. Importing this
package does not choose a backend.
"""

from pfik.viz.scene import draw_arm, draw_scene, scene_figure

__all__ = ["draw_arm", "draw_scene", "scene_figure"]
