"""Output: meshcat scenes, matplotlib figures and the HTML report of what the core computes.

The core never imports this package (``tests/test_lint.py`` checks it); the CLI does, and so do
``toolkit.Scene`` and ``toolkit.show``, loaded on first use. Importing it loads nothing: each
module is imported on its own.

- :mod:`.scene`: :class:`~toolkit.viz.scene.Scene` (a meshcat visualizer with its own server,
  a legend, drawing primitives, static and linked pages) and the colours;
- :mod:`.robot_drawing`: the arm, the ground and the camera; ``robot_scene`` and ``show``;
- :mod:`.problem_scenes`: the scene of a problem's result (``problem_scene``);
- :mod:`.screenshot`: PNGs of scene pages in headless Chromium;
- :mod:`.haptics_draw`, :mod:`.geometry_draw`: haptic scenes and collision shapes in a scene;
- :mod:`.plots`, :mod:`.haptics_plots` (with :mod:`.figure_style`): matplotlib figures;
- :mod:`.report`: the report of every bundled problem (``toolkit report``);
- :mod:`.scene_state` (what a page draws, read back), :mod:`.scene_math` (shape placement),
  :mod:`.meshcat_server` (the scenes' server, a child process).
"""
