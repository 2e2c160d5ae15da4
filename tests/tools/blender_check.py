"""Run by Blender's Python (the bpy module in its own venv): import a .glb and report what Blender made of it.

    python blender_check.py HEAD.glb OUT.png FRAME

Prints one JSON line: the mesh objects, each one's shape keys (Basis first), the animated shape
keys (F-curves on ``key_blocks["<name>"].value``) and whether the object's rotation is animated,
the images, the scene's frame range; renders FRAME with the Workbench engine to OUT.png.
"""

import json
import math
import sys

import bpy
from mathutils import Vector


def fcurves(action):
    """Every F-curve of an action (layered actions of Blender >= 4.4, or the legacy list)."""
    if action is None:
        return []
    if hasattr(action, "layers") and len(action.layers):
        return [fc for layer in action.layers for strip in layer.strips for bag in strip.channelbags for fc in bag.fcurves]
    return list(getattr(action, "fcurves", []))


def main(glb: str, png: str, frame: int) -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=glb)
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    report = {"meshes": [], "images": sorted(i.name for i in bpy.data.images)}
    for o in meshes:
        keys = o.data.shape_keys
        key_curves = fcurves(keys.animation_data.action) if keys and keys.animation_data else []
        node = o if o.animation_data else o.parent
        rot = [fc.data_path for fc in fcurves(node.animation_data.action)] if node is not None and node.animation_data else []
        report["meshes"].append({
            "name": o.name, "vertices": len(o.data.vertices),
            "shape_keys": [k.name for k in keys.key_blocks] if keys else [],
            "animated_keys": sorted({fc.data_path.split('"')[1] for fc in key_curves if fc.data_path.startswith("key_blocks")}),
            "key_frames": max((len(fc.keyframe_points) for fc in key_curves), default=0),
            "rotation_animated": any("rotation" in p for p in rot),
        })
    scene = bpy.context.scene
    report["frame_range"] = [scene.frame_start, scene.frame_end]
    lo = Vector((min(v[i] for o in meshes for v in o.bound_box) for i in range(3)))
    hi = Vector((max(v[i] for o in meshes for v in o.bound_box) for i in range(3)))
    centre = sum((o.matrix_world @ Vector(c) for o in meshes for c in o.bound_box), Vector()) / (8 * len(meshes))
    size = max((o.matrix_world.to_scale()[0] * max(hi - lo)) for o in meshes)
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(cam)
    cam.location = centre + Vector((0.0, -3.0 * size, 0.0))  # glTF +z (the face's front) is Blender's -y
    cam.rotation_euler = (math.pi / 2, 0.0, 0.0)
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.color_type = "TEXTURE"
    scene.render.resolution_x = scene.render.resolution_y = 256
    scene.render.filepath = png
    scene.frame_set(frame)
    bpy.ops.render.render(write_still=True)
    print("REPORT " + json.dumps(report))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
