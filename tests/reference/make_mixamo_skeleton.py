#!/usr/bin/python3
"""Writes tests/fixtures/mixamo_zyx.bvh: a Mixamo-style test skeleton with the 75 joint names
and hierarchy of the ZEGGS skeleton (Hips, Spine..Spine3, Neck, Neck1, Head, HeadEnd,
LeftShoulder, LeftArm, LeftForeArm, LeftHand, finger chains 1-4, the helper joints
LeftForeArmEnd and LeftArmEnd, legs down to ToeBaseEnd with LegEnd and UpLegEnd), every
rotation in Zrotation Yrotation Xrotation order, cm, Y up, facing +Z, the arms in an A-pose
(45 degrees down) at zero rotation, one frame at 30 fps. Offsets are our own numbers, not
taken from any dataset."""
import math, pathlib

ROT = "Zrotation Yrotation Xrotation"
D = math.sqrt(0.5)


def down_out(length, side):  # along the A-pose arm, away from the body
    return (side * length * D, -length * D, 0.0)


def finger(name, side, first, segs):  # joints 1-4, 4 being the tip
    chain = [(name + "1", first)] + [(name + str(k + 2), down_out(s, side)) for k, s in enumerate(segs)]
    return chain


def arm(side):
    s = "Left" if side > 0 else "Right"
    fingers = [
        finger(s + "HandThumb", side, (side * 2.0, -1.0, 3.0), [3.5, 2.8, 2.0]),
        finger(s + "HandIndex", side, (side * 9.5, -9.5, 2.0), [4.0, 2.6, 2.0]),
        finger(s + "HandMiddle", side, (side * 10.0, -10.0, 0.0), [4.4, 2.9, 2.0]),
        finger(s + "HandRing", side, (side * 9.5, -9.5, -1.6), [4.0, 2.7, 2.0]),
        finger(s + "HandPinky", side, (side * 8.5, -8.5, -3.2), [3.1, 2.2, 1.8]),
    ]
    hand_children = [nest(f, down_out(1.0, side)) for f in fingers]
    hand = (s + "Hand", down_out(25.0, side), hand_children)
    fore = (s + "ForeArm", down_out(28.0, side), [hand, nest([(s + "ForeArmEnd", down_out(25.0, side))], (0, 0, 0))])
    upper = (s + "Arm", (side * 14.0, 0.0, 0.0), [fore, nest([(s + "ArmEnd", down_out(28.0, side))], (0, 0, 0))])
    return (s + "Shoulder", (side * 3.0, 8.0, 0.0), [upper])


def nest(chain, end):  # [(name, offset), ...] -> nested joints ending in an End Site
    name, off = chain[0]
    kids = [nest(chain[1:], end)] if len(chain) > 1 else [("End Site", end, [])]
    return (name, off, kids)


def leg(side):
    s = "Left" if side > 0 else "Right"
    foot = nest([(s + "Foot", (0.0, -40.0, 0.0)), (s + "ToeBase", (0.0, -7.0, 13.0)), (s + "ToeBaseEnd", (0.0, 0.0, 6.0))],
                (0.0, 0.0, 0.0))
    lower = (s + "Leg", (0.0, -42.0, 0.0), [foot, nest([(s + "LegEnd", (0.0, -40.0, 0.0))], (0, 0, 0))])
    return (s + "UpLeg", (side * 9.0, -5.0, 0.0), [lower, nest([(s + "UpLegEnd", (0.0, -42.0, 0.0))], (0, 0, 0))])


def skeleton():
    head = nest([("Neck", (0.0, 12.0, 1.0)), ("Neck1", (0.0, 5.0, 0.0)), ("Head", (0.0, 6.0, 1.0)),
                 ("HeadEnd", (0.0, 18.0, 0.0))], (0.0, 0.0, 0.0))
    spine3 = ("Spine3", (0.0, 10.0, 1.0), [head, arm(-1), arm(+1)])
    spine = ("Spine", (0.0, 10.0, -1.0), [("Spine1", (0.0, 10.0, 0.0), [("Spine2", (0.0, 10.0, 0.0), [spine3])])])
    return ("Hips", (0.0, 0.0, 0.0), [spine, leg(-1), leg(+1)])


def fmt(v):
    return " ".join(f"{x:.4f}".rstrip("0").rstrip(".") if x else "0" for x in v)


def write(j, depth, out, count):
    name, off, kids = j
    ind = "\t" * depth
    if name == "End Site":
        out += [ind + "End Site", ind + "{", ind + "\tOFFSET " + fmt(off), ind + "}"]
        return
    out += [ind + ("ROOT " if depth == 0 else "JOINT ") + name, ind + "{", ind + "\tOFFSET " + fmt(off)]
    out.append(ind + "\tCHANNELS " + ("6 Xposition Yposition Zposition " + ROT if depth == 0 else "3 " + ROT))
    count[0] += 6 if depth == 0 else 3
    for k in kids:
        write(k, depth + 1, out, count)
    out.append(ind + "}")


def main():
    out, count = ["HIERARCHY"], [0]
    write(skeleton(), 0, out, count)
    frame = [0.0, 95.0, 0.0] + [0.0] * (count[0] - 3)
    out += ["MOTION", "Frames: 1", "Frame Time: 0.0333333", fmt(frame)]
    path = pathlib.Path(__file__).resolve().parents[1] / "fixtures" / "mixamo_zyx.bvh"
    path.write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
