"""
A report of a plan
==================

``write_report`` writes one A4 sheet per part: the part with its top grasps, the best three
grasps, and the table of the top grasps with their pose. ``full=True`` adds the appendix (the
parameters, a gallery, a page per grasp with its central-axis figure, the distributions; for
the least-friction histogram ``distribution=`` keeps a seeded sample of force-closure grasps,
as ``planargrasp report --full`` asks for). Here as PNG pages in a temporary folder; a
``.pdf`` path writes one PDF.
"""

# sphinx_gallery_start_ignore
# The bundled shapes are opened by path from the repository root (the build runs examples
# in their own folder).
import os
from pathlib import Path

here = Path(globals().get("__file__", "docs/examples/x.py")).resolve()
os.chdir(next(p for p in [Path.cwd(), *here.parents] if (p / "shapes").is_dir()))
# sphinx_gallery_end_ignore
import tempfile
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.image import imread

import planargrasp as pg
from planargrasp.report import write_report

result = pg.plan("shapes/plate-with-hole.wkt", fingers=3, mu=0.5, count=32, top=3)
out = Path(tempfile.mkdtemp()) / "report.png"
written = write_report(result, out)
print(written)

# %%
# The sheet.

pages = sorted(out.parent.glob("*.png"))
print([p.name for p in pages])
fig = Figure(figsize=(8.27, 11.69))
ax = fig.add_axes((0, 0, 1, 1))
ax.imshow(imread(pages[0]))
ax.set_axis_off()
fig
