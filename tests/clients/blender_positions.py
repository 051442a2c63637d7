# Loads BVH files we wrote with Blender's own BVH importer (headless) and compares
# the world joint positions Blender computes with our own FK.
#
#   blender -b --factory-startup --python-exit-code 1 \
#       --python blender_positions.py -- TOLERANCE_MM OURS.json [OURS.json ...]
#
# Each OURS.json is the output of bvh_positions (tests/clients/bvh_positions.c):
# the written file's path, sampled frames, and our world positions in metres per
# joint in file order (end sites included), Y up.
#
# What Blender does with the file (io_anim_bvh/import_bvh.py, Blender 3.4):
# - BVH frame i becomes scene frame frame_start + i (frame_start = 1 here);
# - the armature is converted from the file's Y-up to Blender's Z-up
#   (axis_forward -Z, axis_up Y, baked into the bones by transform_apply), so a
#   Blender point (bx, by, bz) is the file point (bx, bz, -by);
# - joints become bones (head = joint); an End Site becomes its parent bone's tail,
#   unless the End Site is shorter than 0.001 file units (the importer then moves the
#   tail, so those end sites are not compared);
# - no unit conversion (global_scale 1): positions are in file units.
# We read world positions as armature.matrix_world @ pose_bone.head (and .tail)
# after scene.frame_set. Prints one JSON line per file; exits 1 (through
# --python-exit-code) if a bone is missing or a position differs by more than the
# tolerance.
import builtins
import json
import math
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh


def patch_importer():
    # Blender 3.4's importer opens files with mode 'rU', which Python 3.11 rejects.
    import_bvh.open = lambda f, m='r', *a, **k: builtins.open(f, m.replace('U', ''), *a, **k)


def compare(ours, tol_mm):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    patch_importer()
    result = bpy.ops.import_anim.bvh(filepath=ours['written'], update_scene_fps=True,
                                     frame_start=1, use_fps_scale=False, global_scale=1.0,
                                     rotate_mode='NATIVE', axis_forward='-Z', axis_up='Y')
    if result != {'FINISHED'}:
        raise RuntimeError('%s: import failed: %s' % (ours['written'], result))
    arm = bpy.context.object
    if arm is None or arm.type != 'ARMATURE':
        raise RuntimeError('%s: import made no armature' % ours['written'])
    scene = bpy.context.scene
    joints = ours['joints']
    scale = ours['unit_scale_m']

    # Which of our joints Blender has a point for: joints are bone heads; end
    # sites are tails of their parent bone when long enough to be kept.
    points = []  # (our joint index, bone name, 'head' or 'tail')
    for i, j in enumerate(joints):
        if not j['end_site']:
            if j['name'] not in arm.pose.bones:
                raise RuntimeError('%s: joint %r has no bone' % (ours['written'], j['name']))
            points.append((i, j['name'], 'head'))
    for i, j in enumerate(joints):
        if j['end_site'] and math.hypot(*j['offset']) > 0.001:
            points.append((i, joints[j['parent']]['name'], 'tail'))

    max_mm, worst = 0.0, None
    for k, frame in enumerate(ours['frames']):
        scene.frame_set(frame + 1)
        for i, bone, end in points:
            pb = arm.pose.bones[bone]
            p = arm.matrix_world @ (pb.head if end == 'head' else pb.tail)
            # Blender Z-up back to the file's Y-up, then file units to metres.
            x, y, z = p.x * scale, p.z * scale, -p.y * scale
            ox, oy, oz = ours['positions'][k][i]
            mm = 1000.0 * math.sqrt((x - ox) ** 2 + (y - oy) ** 2 + (z - oz) ** 2)
            if math.isnan(mm) or mm > max_mm:
                max_mm, worst = mm, {'joint': joints[i]['name'], 'frame': frame, 'mm': mm}
                if math.isnan(mm):
                    break
    heads = sum(1 for p in points if p[2] == 'head')
    print(json.dumps({'file': ours['written'], 'bones': heads, 'end_sites': len(points) - heads,
                      'frames': len(ours['frames']), 'max_mm': max_mm, 'worst': worst}))
    sys.stdout.flush()
    return max_mm <= tol_mm


def main():
    args = sys.argv[sys.argv.index('--') + 1:]
    tol_mm = float(args[0])
    ok = True
    for path in args[1:]:
        with open(path) as fp:
            ours = json.load(fp)
        if not compare(ours, tol_mm):
            print('blender: %s: difference exceeds %g mm' % (ours['written'], tol_mm),
                  file=sys.stderr)
            ok = False
    if not ok:
        raise SystemExit(1)


main()
