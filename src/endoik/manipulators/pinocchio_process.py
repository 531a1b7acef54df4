"""pinocchio in a process of its own: reading URDF files and the tool's forward kinematics.

pinocchio's native libraries never share a process with XLA's compiler: a long test
session that had loaded them crashed twice inside XLA's compilation (the cause is not
proven; this keeps the two apart).  :func:`call` runs this module as a child process
(``python -m endoik.manipulators.pinocchio_process``), one JSON request on its standard
input and one JSON answer on its standard output.  The child imports numpy and
pinocchio only.

Requests:

* ``{"do": "urdf", "path": ..., "tip": ...}`` → the chain's joints, the tool's placement
  and its frame's name (or ``{"error": ...}``);
* ``{"do": "tools", "arm": ..., "xs": [[...], ...]}`` → the tool's 4 × 4 pose in the arm's
  base frame for each joint vector, by pinocchio's forward kinematics: from the URDF
  file itself for an arm read from one, else from a model built joint by joint.
"""

from __future__ import annotations

import json
import subprocess
import sys

TIMEOUT = 120.0
"""Seconds the child may take (pinocchio's import and a batch of forward kinematics)."""


def call(request: dict) -> dict:
    """Run one request in a child process and return its answer."""
    from ..common.errors import InputError

    try:
        done = subprocess.run(
            [sys.executable, "-m", "endoik.manipulators.pinocchio_process"],
            input=json.dumps(request),
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )
    except subprocess.TimeoutExpired:
        raise InputError("pinocchio", f"an answer within {TIMEOUT:g} s", "none") from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise InputError("pinocchio", "pinocchio (PyPI `pin`) installed and working", last)
    return json.loads(done.stdout)


def _urdf(pin, request: dict) -> dict:
    import numpy as np

    try:
        model = pin.buildModelFromUrdf(request["path"])
    except Exception as exc:  # pinocchio's parser refused the file
        return {"error": f"a URDF file pinocchio can read ({exc})"}
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    joints = []
    for i in range(1, model.njoints):
        if model.parents[i] != i - 1:
            return {"error": f"a serial chain (joint {model.names[i]!r} branches)"}
        if model.joints[i].nq != 1 or model.joints[i].nv != 1:
            return {"error": f"revolute or prismatic joints (joint {model.names[i]!r})"}
        S = np.asarray(data.joints[i].S).reshape(6)
        kind = "revolute" if np.linalg.norm(S[3:]) > 0.5 else "prismatic"
        axis = S[3:] if kind == "revolute" else S[:3]
        q = model.idx_qs[i]
        joints.append(
            {
                "kind": kind,
                "origin": np.asarray(model.jointPlacements[i].homogeneous).reshape(16).tolist(),
                "axis": (axis / np.linalg.norm(axis)).tolist(),
                "lower": float(model.lowerPositionLimit[q]),
                "upper": float(model.upperPositionLimit[q]),
                "name": str(model.names[i]),
            }
        )
    if not joints:
        return {"error": "at least one movable joint"}
    last = model.njoints - 1
    frames = [f for f in model.frames if f.parentJoint == last]
    if request.get("tip") is not None:
        frames = [f for f in model.frames if f.name == request["tip"] and f.parentJoint == last]
        if not frames:
            return {"error": f"a frame {request['tip']!r} on the chain's last joint"}
    if not frames:
        return {"error": "a frame on the chain's last joint for the tool"}
    return {
        "joints": joints,
        "tip": np.asarray(frames[-1].placement.homogeneous).reshape(16).tolist(),
        "tool_frame": str(frames[-1].name),
        "name": str(model.name),
    }


def _model(pin, arm: dict):
    import numpy as np

    if arm.get("source") is not None:
        model = pin.buildModelFromUrdf(arm["source"])
        return model, model.getFrameId(arm["tool_frame"])
    model = pin.Model()
    parent = 0
    for k, joint in enumerate(arm["joints"]):
        axis = np.asarray(joint["axis"], dtype=float)
        jm = (
            pin.JointModelRevoluteUnaligned(axis)
            if joint["kind"] == "revolute"
            else pin.JointModelPrismaticUnaligned(axis)
        )
        placement = pin.SE3(np.asarray(joint["origin"], dtype=float).reshape(4, 4))
        parent = model.addJoint(parent, jm, placement, joint.get("name") or f"j{k + 1}")
    tip = pin.SE3(np.asarray(arm["tip"], dtype=float).reshape(4, 4))
    frame = model.addFrame(pin.Frame("tool", parent, 0, tip, pin.FrameType.OP_FRAME))
    return model, frame


def _tools(pin, request: dict) -> dict:
    import numpy as np

    model, frame = _model(pin, request["arm"])
    data = model.createData()
    out = []
    for x in request["xs"]:
        pin.framesForwardKinematics(model, data, np.asarray(x, dtype=float))
        out.append(np.asarray(data.oMf[frame].homogeneous).tolist())
    return {"tools": out}


def main() -> None:
    import pinocchio as pin

    request = json.loads(sys.stdin.read())
    answer = {"urdf": _urdf, "tools": _tools}[request["do"]](pin, request)
    sys.stdout.write(json.dumps(answer))


if __name__ == "__main__":
    main()
