# Imports a BVH written by `effort` into Blender and compares it with the joints it came from.
# Run inside Blender (it needs bpy):
#   blender -b --factory-startup --python tools/blender_bvh_check.py -- M.bvh J.npy NAME,NAME,...
# NAME,... are the joints of J.npy in order (SMPL-22: see framework/motion/skeletons/smpl22.yaml).
# Prints one JSON line: bones, fps, frames, the worst joint position error in metres, and the worst
# angle between each single-child bone's posed direction and the bone it should follow.
import builtins
import json
import sys

import addon_utils
import bpy
import numpy as np

argv = sys.argv[sys.argv.index("--") + 1:]
if len(argv) != 3:
    sys.exit("usage: blender -b --python blender_bvh_check.py -- M.bvh J.npy NAME,NAME,...")
bvh_path, npy_path, names = argv[0], argv[1], argv[2].split(",")

bpy.ops.wm.read_factory_settings(use_empty=True)
addon_utils.enable("io_anim_bvh")
from io_anim_bvh import import_bvh  # noqa: E402

# Blender 3.4's importer opens files with mode 'rU', which Python 3.11 (Debian's Blender) refuses;
# the mode flag is all that differs, the parser is Blender's own.
import_bvh.open = lambda p, mode="r", *a, **k: builtins.open(p, mode.replace("U", ""), *a, **k)

bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=0.01, axis_forward="-Z", axis_up="Y",
                        update_scene_fps=True, update_scene_duration=True)
arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
scene = bpy.context.scene
joints = np.load(npy_path)
if joints.shape[1] != len(names):
    sys.exit(f"{npy_path}: {joints.shape[1]} joints but {len(names)} names")


def to_y_up(v):
    # The importer turns BVH's Y-up frame into Blender's Z-up one: (x, y, z) -> (x, -z, y).
    return np.array([v[0], v[2], -v[1]])


index = {n: i for i, n in enumerate(names)}
single_child = {}
for b in arm.data.bones:
    if len(b.children) == 1:
        single_child[b.name] = b.children[0].name

position_error = 0.0
direction_error = {n: 0.0 for n in single_child}
action = arm.animation_data.action
first, last = (int(round(f)) for f in action.frame_range)
for f in range(joints.shape[0]):
    scene.frame_set(first + f)
    for n in names:
        head = to_y_up(arm.matrix_world @ arm.pose.bones[n].head)
        position_error = max(position_error, float(np.abs(head - joints[f, index[n]]).max()))
    for n, c in single_child.items():
        m = arm.matrix_world @ arm.pose.bones[n].matrix
        posed = to_y_up(m.col[1][:3])  # a Blender bone points along its Y axis, head to tail
        want = joints[f, index[c]] - joints[f, index[n]]
        cos = float(np.dot(posed, want) / (np.linalg.norm(posed) * np.linalg.norm(want) + 1e-12))
        direction_error[n] = max(direction_error[n], float(np.degrees(np.arccos(min(1.0, max(-1.0, cos))))))

print("BLENDER_BVH_CHECK " + json.dumps({
    "bones": len(arm.pose.bones),
    "fps": scene.render.fps / scene.render.fps_base,
    "frames": last - first + 1,
    "max_position_error_m": position_error,
    "max_bone_direction_error_deg": direction_error,
}))
