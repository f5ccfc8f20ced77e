# Blender's own BVH importer as the oracle of a retargeted BVH (run by test_viewers.sh, in
# Blender's embedded Python, not the system's):
#   blender -b --factory-startup --python-exit-code 1 --python blender_check.py -- OUT.bvh REF.json N
# N: the joint count of the target skeleton. REF.json (tg_fk_reference fk) holds our forward kinematics. Imported with Blender's defaults
# (what a user gets from File > Import > Motion Capture): scale 1 (BVH units become Blender
# units), Euler orders as in the file ("NATIVE"), axes converted from BVH's Y-up, -Z-forward to
# Blender's Z-up: BVH (x, y, z) is Blender (x, -z, y). Checks that the armature has one bone per
# BVH joint (end sites are bone tails, not bones) with the file's names, that the action has the
# file's frame count, and that every bone's head (and every leaf's tail at an end site) is
# where our forward kinematics puts that joint, at each reference frame, within 1e-3 units.
# Exits 1 on any mismatch.
#
# Debian's Blender 3.4.1 runs Python 3.11, where the importer's open(path, 'rU') fails ("invalid
# mode"; 'U' was removed in 3.11, upstream Blender 3.4 bundles 3.10). The importer itself is
# left as it is; only its `open` drops the 'U' (a no-op since Python 3.0).
import builtins
import json
import sys

import bpy
from mathutils import Vector


def open_without_u(path, mode="r", *args, **kwargs):
    return builtins.open(path, mode.replace("U", ""), *args, **kwargs)


def importer_module():
    import io_anim_bvh.import_bvh as module  # the add-on the operator runs (enabled by default)
    module.open = open_without_u
    return module

TOLERANCE = 1e-3  # cm; Blender computes in float32 on values of ~100


def main(bvh_path, ref_path, target_bones):
    target_bones = int(target_bones)
    with open(ref_path) as f:
        ref = json.load(f)
    joints = ref["joints"]
    errors = []
    importer_module()
    bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=1.0, rotate_mode="NATIVE", axis_forward="-Z",
                            axis_up="Y", frame_start=1, use_fps_scale=False, update_scene_duration=True)
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    names = [j["name"] for j in joints if not j["end_site"]]
    bones = [b.name for b in arm.data.bones]
    if sorted(bones) != sorted(names):
        errors.append(f"bones {len(bones)} {sorted(set(bones) ^ set(names))[:5]}, expected the {len(names)} joints")
    if len(bones) != target_bones:
        errors.append(f"{len(bones)} bones, the target skeleton has {target_bones} joints")
    action = arm.animation_data.action
    frames = min(len(c.keyframe_points) for c in action.fcurves)
    if frames != ref["frames"] or max(len(c.keyframe_points) for c in action.fcurves) != frames:
        errors.append(f"action has {frames} keyframes per curve, the file {ref['frames']} frames")
    if tuple(action.frame_range) != (1.0, float(ref["frames"])):  # frame_start 1
        errors.append(f"action spans frames {tuple(action.frame_range)}, expected 1..{ref['frames']}")

    def blender(p):  # BVH axes to Blender's (axis_forward -Z, axis_up Y)
        return Vector((p[0], -p[2], p[1]))

    worst = 0.0
    for frame, rows in ref["positions"].items():
        bpy.context.scene.frame_set(int(frame) + 1)
        for k, j in enumerate(joints):
            if j["end_site"]:
                parent = joints[j["parent"]]["name"]
                pb = arm.pose.bones[parent] if parent in arm.pose.bones else None
                length = (blender(rows[k]) - blender(rows[j["parent"]])).length
                if pb is None or length < 1e-3:  # Blender lengthens zero-length bones
                    continue
                got = arm.matrix_world @ pb.tail
                what = f"{parent} tail (end site)"
            else:
                if j["name"] not in arm.pose.bones:
                    continue  # reported above
                got = arm.matrix_world @ arm.pose.bones[j["name"]].head
                what = f"{j['name']} head"
            err = (got - blender(rows[k])).length
            worst = max(worst, err)
            if err > TOLERANCE:
                errors.append(f"frame {frame}: {what} at {tuple(got)}, expected {tuple(blender(rows[k]))} ({err:.4g})")
    print(f"blender_check: {len(bones)} bones, {frames} frames, {len(ref['positions'])} frames compared, "
          f"worst position error {worst:.3g}")
    for e in errors[:20]:
        print("blender_check: MISMATCH", e)
    return 1 if errors else 0


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(args) != 3:
        print("usage: blender -b --python blender_check.py -- OUT.bvh REF.json TARGET_JOINTS")
        sys.exit(2)
    sys.exit(main(*args))
