# SPDX-License-Identifier: GPL-3.0-or-later
"""The one place that imports `shader_nodes`, this package's sibling: its pure modules here, its
Blender-facing node builders in `siblings.blender`.

The repository root is the extension package. Installed, both packages sit under Blender's extension
package (`bl_ext.<repository>.npr_anatomy.npr_anatomy_addon` and `bl_ext.<repository>.npr_anatomy.
shader_nodes`) and a relative import reaches the sibling; under pytest, `python -m npr_anatomy_addon`
and scripts the root is on `sys.path`, both packages are top-level, and a relative import beyond
`npr_anatomy_addon` would fail. So the import is written both ways, chosen by this module's own name,
and every module of the package imports `shader_nodes` from here (static imports: an IDE, grep and a
type checker follow them):

```python
from ..siblings import schema, styles           # pure (no Blender)
from ..siblings.blender import material         # node builders (import bpy)
```

`shader_nodes` is the lower layer (schema, style registry, node builders) and never imports this
package, so there is no cycle.
"""

if __name__.count(".") > 1:  # installed: <extension package>.npr_anatomy_addon.siblings
    from ... import shader_nodes
    from ...shader_nodes import effects, handle, image_files, kinds, schema, styles
    from ...shader_nodes.styles import filtered
else:  # the repository root on sys.path
    import shader_nodes
    from shader_nodes import effects, handle, image_files, kinds, schema, styles
    from shader_nodes.styles import filtered

__all__ = ["effects", "filtered", "handle", "image_files", "kinds", "schema", "shader_nodes", "styles"]
