"""BVH joint names to canonical joints: a table of names seen in common rigs, and for rigs named otherwise a
split of each name into a side and a body part. Kept with the BVH reader (bvh.py), the only reader of BVH names;
tgt_dataset/skeletons.py holds the skeleton definitions these names are matched onto."""

from __future__ import annotations

import re

# BVH joint names seen in common rigs (CMU, Mixamo, PyMO, BEAT), lower-cased, for each canonical joint.
BVH_NAME_CANDIDATES: dict[str, tuple[str, ...]] = {
    "pelvis": ("hips", "hip", "pelvis", "root", "mixamorig:hips"),
    "spine": ("spine1", "spine", "chest", "mixamorig:spine1", "lowerback", "spine2"),
    "neck": ("neck", "neck1", "mixamorig:neck", "upperneck"),
    "head": ("head", "mixamorig:head"),
    "l_shoulder": ("leftarm", "leftupperarm", "lshoulder", "l_upperarm", "mixamorig:leftarm", "lhumerus",
                   "upperarm_l", "leftshoulder_end"),
    "l_elbow": ("leftforearm", "leftlowerarm", "lelbow", "l_forearm", "mixamorig:leftforearm", "lradius",
                "lowerarm_l"),
    "l_wrist": ("lefthand", "lwrist", "l_hand", "mixamorig:lefthand", "hand_l"),
    "r_shoulder": ("rightarm", "rightupperarm", "rshoulder", "r_upperarm", "mixamorig:rightarm", "rhumerus",
                   "upperarm_r"),
    "r_elbow": ("rightforearm", "rightlowerarm", "relbow", "r_forearm", "mixamorig:rightforearm", "rradius",
                "lowerarm_r"),
    "r_wrist": ("righthand", "rwrist", "r_hand", "mixamorig:righthand", "hand_r"),
    "l_hip": ("leftupleg", "leftupperleg", "lhip", "lfemur", "mixamorig:leftupleg", "thigh_l"),
    "r_hip": ("rightupleg", "rightupperleg", "rhip", "rfemur", "mixamorig:rightupleg", "thigh_r"),
}


# Fallback for rigs named otherwise ("Bip01 L UpperArm", "b_l_forearm", "L_Hand", "RightUpperLeg"): the name
# is split into a side and a body part; parts in order of preference (CMU's LHipJoint starts at the pelvis and
# a rig's LeftShoulder is usually the collar bone, so the upper leg and upper arm win over them).
_SIDED_PARTS = {
    "shoulder": ("upperarm", "arm", "uparm", "humerus", "shoulder"),
    "elbow": ("forearm", "lowerarm", "elbow", "radius", "ulna"),
    "wrist": ("hand", "wrist"),
    "hip": ("upleg", "upperleg", "thigh", "femur", "hip"),
}
_SIDE_WORDS = {"left": "l", "l": "l", "right": "r", "r": "r"}
_PREFIXES = ("bip001", "bip01", "b", "def", "mixamorig", "jnt", "joint")


def parse_joint_name(name: str) -> tuple[str, str]:
    """(side, part) of a rig joint name: side 'l', 'r' or '' and the rest lower-cased without separators or
    rig prefixes. 'Bip01 L UpperArm' -> ('l', 'upperarm'); 'b_r_forearm' -> ('r', 'forearm');
    'LeftArm' -> ('l', 'arm'); 'upperarm_l' -> ('l', 'upperarm'); 'Neck1' -> ('', 'neck1')."""
    words = [w for w in re.split(r"[^a-z0-9]+", name.split(":")[-1].lower()) if w]
    while len(words) > 1 and words[0] in _PREFIXES:
        words = words[1:]
    side = ""
    for i in (0, len(words) - 1):
        if len(words) > 1 and words[i] in _SIDE_WORDS:
            side = _SIDE_WORDS[words.pop(i)]
            break
    rest = "".join(words)
    if not side:
        for word, s in (("left", "l"), ("right", "r")):
            if rest.startswith(word) and len(rest) > len(word):
                side, rest = s, rest[len(word):]
                break
    if not side and len(rest) > 1 and rest[0] in "lr" and rest[1:] in {p for ps in _SIDED_PARTS.values() for p in ps}:
        side, rest = rest[0], rest[1:]
    return side, rest


# Stems of the joints that may be a rig's neck or spine (a rig often has several: Neck, Neck1; Spine..Spine3).
_TRUNK_STEMS = {"neck": ("neck", "upperneck"), "spine": ("spine", "chest", "upperchest", "lowerback", "torso")}


def could_be_trunk_joint(name: str, canon: str) -> bool:
    """Whether rig joint `name` could be the canonical `canon` ("neck" or "spine") by its name alone."""
    side, part = parse_joint_name(name)
    return name.lower() in BVH_NAME_CANDIDATES[canon] or (not side and part.startswith(_TRUNK_STEMS[canon]))


def _fallback_match(canon: str, parsed: dict[str, tuple[str, str]]) -> str | None:
    side, _, part = canon.partition("_") if canon[:2] in ("l_", "r_") else ("", "", canon)
    if side:
        for want in _SIDED_PARTS[part]:
            for name, (s, p) in parsed.items():
                if s == side and p == want:
                    return name
        return None
    wants = {"pelvis": ("hips", "pelvis", "hip", "root"), "head": ("head",),
             "neck": ("neck", "neck0", "neck1", "upperneck"),
             "spine": ("spine", "spine0", "spine1", "spine2", "chest", "torso", "lowerback")}[canon]
    for want in wants:
        for name, (s, p) in parsed.items():
            if not s and p == want:
                return name
    return None


def bvh_joint_map(joint_names: list[str]) -> dict[str, tuple[str, ...]]:
    """Canonical joint -> BVH joint name, matched case-insensitively against known rig names, then (for joints
    still unmatched) by side and body part (`parse_joint_name`)."""
    lower = {n.lower(): n for n in joint_names}
    out = {}
    for canon, cands in BVH_NAME_CANDIDATES.items():
        for c in cands:
            if c in lower:
                out[canon] = (lower[c],)
                break
    parsed = {n: parse_joint_name(n) for n in joint_names}
    taken = {v[0] for v in out.values()}
    for canon in BVH_NAME_CANDIDATES:
        if canon not in out:
            found = _fallback_match(canon, {n: sp for n, sp in parsed.items() if n not in taken})
            if found is not None:
                out[canon] = (found,)
                taken.add(found)
    return out
