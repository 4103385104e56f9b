"""meshcat scenes from Python: the arm at q (toolkit.show), and a problem's scene with the solver's
real path, written as a self-contained page (open it in a browser; its button replays the motion).
Run: python examples/10_view_scene.py
"""

from _common import out_dir

import toolkit
from toolkit.bundled import problems_dir
from toolkit.viz.problem_scenes import problem_scene

robot = toolkit.load_robot("rrpr")
with toolkit.show(robot, [0.3, 0.9, 0.2, 0.0]) as scene:  # live: the server ends with the block
    print(f"live scene at {scene.url()} (a browser on this machine can open it)")
    print("legend:", scene.legend_text())
    page = out_dir() / "rrpr.html"
    page.write_text(scene.page())
    print(f"page: {page} ({page.stat().st_size / 1e6:.1f} MB, self-contained)")

result = toolkit.run_problem(toolkit.load_problem(problems_dir() / "phantom_singular_start_ik.yaml"))
with problem_scene(result) as scene:
    page = out_dir() / "phantom_singular_start_ik.html"
    page.write_text(scene.page())
    print(
        f"page: {page}: {result.outcome.results['status']} after {len(result.outcome.series['q'])} iterates"
    )
