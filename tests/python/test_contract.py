"""The contract's one home: training/contract.py reads contract/*.json, the feature blocks agree with the
joint count, and the modules that use the protocol take their numbers from it (not their own copies)."""

import json

from training import contract as C
from training import features, metrics, normalisation, skeleton


def test_blocks_match_the_joint_count():
    J = C.NUM_JOINTS
    assert J == len(C.JOINTS) == len(C.PARENTS) == C.PROTOCOL["jointCount"]
    assert C.INPUT_BLOCKS == [("p", 3 * J), ("q", 4 * J), ("r", 3), ("s", 3 * J)]
    assert C.OUTPUT_BLOCKS == [("q", 4 * J), ("r", 3)]
    assert C.FOOT_JOINTS == [*C.CANONICAL["footJoints"]["left"], *C.CANONICAL["footJoints"]["right"]]


def test_modules_use_the_contract():
    assert features.INPUT_BLOCKS is C.INPUT_BLOCKS and features.OUTPUT_BLOCKS is C.OUTPUT_BLOCKS
    assert normalisation.INPUT_BLOCKS is C.INPUT_BLOCKS
    assert skeleton.JOINTS is C.JOINTS and skeleton.HEIGHT_JOINTS is C.HEIGHT_JOINTS
    for name in ("SHORT_WINDOW", "SHORT_MIN_TAIL", "FLOOR_PERCENTILE", "CONTACT_SPEED", "CONTACT_HEIGHT",
                 "BELOW_FLOOR_TOLERANCE_CM", "UNIFORM_SCALES", "JOINTS", "PARENTS", "FOOT_JOINTS", "CAPSULES",
                 "CAPSULE_NEIGHBOUR_HOPS", "HAND_CAPSULES", "HAND_CONTACT"):
        assert getattr(metrics, name) is getattr(C, name), name


def test_protocol_file_values():
    doc = json.loads(C.PROTOCOL_PATH.read_text())
    e = doc["evaluation"]
    assert (C.SHORT_WINDOW, C.SHORT_MIN_TAIL, C.FLOOR_PERCENTILE) == (e["shortWindow"], e["shortMinTail"], e["floorPercentile"])
    assert C.UNIFORM_SCALES == tuple(e["uniformScales"])


def test_self_contact_capsules():
    sc = json.loads(C.PROTOCOL_PATH.read_text())["evaluation"]["selfContact"]
    assert C.CAPSULES == sc["capsules"] and C.HAND_CONTACT == sc["handContact"]
    assert C.CAPSULE_NEIGHBOUR_HOPS == sc["neighbourHops"]
    names = [c["name"] for c in C.CAPSULES]
    assert len(set(names)) == len(names) and all(h in names for h in C.HAND_CAPSULES)
    for c in C.CAPSULES:
        assert c["from"] in C.JOINTS and c["to"] in C.JOINTS and c["group"] in ("body", "left", "right")
        assert 0 < c["radius"] < 0.2 and c["extend"] >= 0
