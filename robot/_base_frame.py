"""The model's base frame: the URDF's root link frame, turned where it does not face forward with the soles flat.

The sagittal model needs the base's x forward and its z up, up to a pitch, when both soles are flat (the soles'
frames are the world's at the nominal posture). Some URDFs put the root link's frame otherwise: iCub's faces
backwards (turned 180° about z) and leans 3.6°. Such a model is re-rooted: its base frame becomes the soles'
orientation at the nominal posture, B' = B·offset with ``offset`` a rotation, by expressing the root body's
inertia, its child joints' placements and its frames in B'. The robot is the same; only its free flyer's frame
moved. Whatever places the URDF's own root link (the viewer, the simulator) composes ``offset⁻¹``:
T_world_B = T_world_B'·offset⁻¹ (:func:`urdf_root_pose`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["PITCH_TOLERANCE", "base_offset", "off_pitch", "reroot", "urdf_root_pose"]

#: Largest off-pitch part of the base's orientation to the soles that needs no re-rooting [-] (rotation entries).
PITCH_TOLERANCE = 1e-9


def off_pitch(R: np.ndarray) -> float:
    """How far a rotation matrix is from a pure pitch (about y): its y column's and row's distance from (0, 1, 0) [-].

    (A turn by 180° about z has no off-diagonal entry there, but R_yy = −1.)
    """
    return float(abs(R[0, 1]) + abs(R[1, 0]) + abs(R[1, 2]) + abs(R[2, 1]) + abs(1.0 - R[1, 1]))


def base_offset(model: pin.Model, q: np.ndarray, sole_frame_id: int) -> pin.SE3:
    """The rotation from the root link's frame to the sole's at ``q`` (base at identity); identity when pure pitch."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    R_base_sole = data.oMf[sole_frame_id].rotation
    if off_pitch(R_base_sole) <= PITCH_TOLERANCE:
        return pin.SE3.Identity()
    return pin.SE3(np.array(R_base_sole), np.zeros(3))


def reroot(model: pin.Model, offset: pin.SE3) -> None:
    """Express the root body (joint 1) of ``model`` in the frame B' = B·offset, in place."""
    if offset.isIdentity():
        return
    model.inertias[1] = offset.actInv(model.inertias[1])
    for j in range(2, model.njoints):
        if model.parents[j] == 1:
            model.jointPlacements[j] = offset.actInv(model.jointPlacements[j])
    for i in range(model.nframes):
        frame = model.frames[i]
        if frame.parentJoint == 1:
            frame.placement = offset.actInv(frame.placement)
            model.frames[i] = frame


def urdf_root_pose(T_world_base: pin.SE3, offset: pin.SE3) -> pin.SE3:
    """The pose of the URDF's root link [m, rad] for the model's base pose ``T_world_base`` (B')."""
    return T_world_base * offset.inverse()
