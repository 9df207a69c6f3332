"""gbc_handle: learning the natural grasping component (paper section 5).

A small MLP compares two parts' superquadric codes and says which one a person grasps;
many-part objects are reduced pair by pair. Inference uses the shipped weights
(`weights/handle_mlp.json`) and never trains; `gbc train-handle` reproduces them.
"""

from gbc_handle.classify import choose_handle
from gbc_handle.model import HandleModel, load_model
from gbc_handle.params import HandleParams

__all__ = ["HandleModel", "HandleParams", "choose_handle", "load_model"]
