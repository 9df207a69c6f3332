"""Each finger's reachable workspace, sampled once per hand (paper 7.4.2, after RLG).

The RLG approximation is a sphere per finger (centre and radius of its sampled pad
points, in the wrist frame); the samples themselves are kept as the finer model: the
nearest one to a target is the IK's starting posture, and a target farther than
`reach_margin` from every sample is skipped before any IK runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from gbc_hands.kinematics import HandModel

SAMPLES_PER_FINGER = 1500
WORKSPACE_SEED = 0  # the workspace is a property of the hand, not of a request


@dataclass
class FingerWorkspace:
    center: np.ndarray  # (3,) wrist frame
    radius: float
    points: np.ndarray  # (S, 3) sampled pad points, wrist frame
    normals: np.ndarray  # (S, 3) their pad normals
    postures: np.ndarray  # (S, A) the actuated postures that reach them
    tree: cKDTree
    spacing: float  # median distance between neighbouring samples

    def in_sphere(self, points: np.ndarray) -> np.ndarray:
        return np.linalg.norm(points - self.center, axis=-1) <= self.radius

    def nearest(self, point: np.ndarray) -> tuple[float, int]:
        distance, index = self.tree.query(point)
        return float(distance), int(index)

    def nearest_postures(self, points: np.ndarray) -> np.ndarray:
        """(M, A) the sampled postures whose pads lie nearest each of `points` (M, 3): the IK
        starts of several tries, in one query."""
        return self.postures[self.tree.query(points)[1]]


def finger_workspaces(model: HandModel, samples: int = SAMPLES_PER_FINGER) -> list[FingerWorkspace]:
    """Sample every finger's joints uniformly within limits (others in the open posture)."""
    rng = np.random.default_rng(WORKSPACE_SEED)
    base = model.spec.posture("open")
    workspaces = []
    for finger, joints in enumerate(model.finger_joints):
        postures = np.repeat(base[None], samples, axis=0)
        postures[:, joints] = rng.uniform(model.lower[joints], model.upper[joints], (samples, joints.size))
        keep = np.array([model.within_limits(p) for p in postures])
        postures = postures[keep]
        frames = [model.pad_frames(p) for p in postures]
        points = np.array([f[0][finger] for f in frames])
        normals = np.array([f[1][finger] for f in frames])
        center = points.mean(axis=0)
        tree = cKDTree(points)
        spacing = float(np.median(tree.query(points, k=2)[0][:, 1]))
        workspaces.append(FingerWorkspace(
            center=center,
            radius=float(np.linalg.norm(points - center, axis=1).max()),
            points=points, normals=normals, postures=postures, tree=tree, spacing=spacing,
        ))
    return workspaces
