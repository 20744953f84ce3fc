# The subdivision job of subdivide.kiln.json done in Blender, as a peer to
# measure kiln against (docs/performance.md, "Whole bakes"):
#   blender -b --factory-startup --python blender_subdivide.py -- OUT.glb
# A 316 x 316 grid, a Subdivision Surface modifier at level 2, smooth
# shading, and a glTF export with the modifier applied.
import sys

import numpy

# Blender 3.4's glTF add-on still uses numpy.bool, which numpy 1.24 removed.
numpy.bool = bool

import bpy  # noqa: E402

out = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=316, y_subdivisions=316, size=2.0)
grid = bpy.context.active_object
quads = len(grid.data.polygons)
if quads != 316 * 316:
    sys.exit(f"blender_subdivide.py: the grid has {quads} faces, not 316 x 316")
subsurf = grid.modifiers.new("subdivide", "SUBSURF")
subsurf.levels = 2
subsurf.render_levels = 2
bpy.ops.object.shade_smooth()
bpy.ops.export_scene.gltf(filepath=out, export_format="GLB", export_apply=True)
