#!/usr/bin/env python3
"""Writes samples/hop_wave.bvh: a short procedural motion (walk in place, wave, hop) on a
Mixamo-named rig in centimetres at 30 fps, so that `psp convert` exercises name mapping,
unit detection, channel orders and resampling. Our own data, no third-party content.

    python3 scripts/make_sample.py > samples/hop_wave.bvh
"""
import math

FPS = 30
SECONDS = 3.0
# joint, parent, offset (cm, T-pose rest), channel order
JOINTS = [
    ("Hips", None, (0, 98, 0)),
    ("Spine", "Hips", (0, 12, -1)), ("Spine1", "Spine", (0, 13, 1)), ("Spine2", "Spine1", (0, 6, 0)),
    ("Neck", "Spine2", (0, 21, -2)), ("Head", "Neck", (0, 9, 3)),
    ("LeftShoulder", "Spine2", (7, 11, -2)), ("LeftArm", "LeftShoulder", (12, 4, -1)),
    ("LeftForeArm", "LeftArm", (26, 0, -1)), ("LeftHand", "LeftForeArm", (26, 1, 0)),
    ("RightShoulder", "Spine2", (-7, 11, -2)), ("RightArm", "RightShoulder", (-12, 4, -1)),
    ("RightForeArm", "RightArm", (-26, 0, -1)), ("RightHand", "RightForeArm", (-26, 1, 0)),
    ("LeftUpLeg", "Hips", (9, -8, -1)), ("LeftLeg", "LeftUpLeg", (1, -39, 0)),
    ("LeftFoot", "LeftLeg", (-1, -42, -3)), ("LeftToeBase", "LeftFoot", (2, -6, 13)),
    ("RightUpLeg", "Hips", (-9, -8, -1)), ("RightLeg", "RightUpLeg", (-1, -39, 0)),
    ("RightFoot", "RightLeg", (1, -42, -3)), ("RightToeBase", "RightFoot", (-2, -6, 13)),
]
ORDER = "ZXY"  # intrinsic, as listed in CHANNELS


def children(name):
    return [j for j in JOINTS if j[1] == name]


def write_joint(j, depth, out):
    name, parent, off = j
    ind = "  " * depth
    out.append(f"{ind}{'ROOT' if parent is None else 'JOINT'} mixamorig:{name}")
    out.append(ind + "{")
    out.append(f"{ind}  OFFSET {off[0]} {off[1] if parent else 0} {off[2]}")
    chans = " ".join(c + "rotation" for c in ORDER)
    out.append(f"{ind}  CHANNELS {'6 Xposition Yposition Zposition ' if parent is None else '3 '}{chans}")
    kids = children(name)
    for k in kids:
        write_joint(k, depth + 1, out)
    if not kids:
        out.append(f"{ind}  End Site")
        out.append(ind + "  {")
        out.append(f"{ind}    OFFSET 0 {10 if name == 'Head' else 0} {0 if name == 'Head' else 5}")
        out.append(ind + "  }")
    out.append(ind + "}")


def pose(t):
    """Per joint (z, x, y) degrees and the root position (cm)."""
    walk = math.sin(2 * math.pi * 1.0 * t)
    hop = 2.0 <= t <= 2.6
    crouch = max(0.0, math.sin(math.pi * (t - 1.7) / 0.3)) if 1.7 <= t <= 2.0 else 0.0
    r = {name: (0.0, 0.0, 0.0) for name, _, _ in JOINTS}
    # legs: hip flexion is a negative x rotation (the thigh swings forward), knees bend positive
    r["LeftUpLeg"] = (0, -25 * max(0, walk) - 40 * crouch, 0)
    r["RightUpLeg"] = (0, -25 * max(0, -walk) - 40 * crouch, 0)
    r["LeftLeg"] = (0, 45 * max(0, walk) + 70 * crouch, 0)
    r["RightLeg"] = (0, 45 * max(0, -walk) + 70 * crouch, 0)
    r["LeftFoot"] = (0, -20 * max(0, walk) - 30 * crouch, 0)
    r["RightFoot"] = (0, -20 * max(0, -walk) - 30 * crouch, 0)
    # arms down (about z), the right one waves from t = 0.8 s
    r["LeftArm"] = (-70, 20 * walk, 0)
    wave = min(1.0, max(0.0, (t - 0.8) / 0.4))
    r["RightArm"] = (70 - 140 * wave, -20 * walk * (1 - wave), 0)
    r["RightForeArm"] = (-30 * wave * math.sin(2 * math.pi * 2.5 * t), 0, -60 * wave)
    r["Spine"] = (3 * walk, 5 * crouch, 5 * walk)
    r["Head"] = (0, 10 * wave, 15 * math.sin(2 * math.pi * 0.5 * t))
    y = 98 - 14 * crouch
    if hop:  # ballistic: 0.6 s in the air
        u = t - 2.0
        y = 98 + 300 * u - 0.5 * 981 * u * u
    return r, (2 * math.sin(2 * math.pi * 0.5 * t), y, 5 * t)


def main():
    out = ["HIERARCHY"]
    write_joint(JOINTS[0], 0, out)
    n = int(SECONDS * FPS) + 1
    out += ["MOTION", f"Frames: {n}", f"Frame Time: {1.0 / FPS:.7f}"]
    order = []

    def walk_order(name):
        order.append(name)
        for k in children(name):
            walk_order(k[0])

    walk_order("Hips")
    for f in range(n):
        r, root = pose(f / FPS)
        vals = [f"{v:.4f}" for v in root]
        for name in order:
            z, x, y = r[name]
            vals += [f"{z:.4f}", f"{x:.4f}", f"{y:.4f}"]
        out.append(" ".join(vals))
    print("\n".join(out))


if __name__ == "__main__":
    main()
