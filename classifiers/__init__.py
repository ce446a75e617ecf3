"""The sensing core: MFCC front end, the paper's recurrent networks, and the streaming belief for the env.

    from classifiers import SensingCore
    core = SensingCore.load_default()      # classifiers/checkpoints/default.pt
    core.reset()
    for i in range(len(recording.segments)):  # one update per shake of a backend's Recording
        belief = core.update(recording.shake(i), recording.sample_rate)  # probs in core.labels order, weight_g, ...
"""

from .checkpoint import CheckpointMismatchError, fingerprint, load_checkpoint, save_checkpoint
from .features import FeatureSettings, mfcc
from .networks import PaperMaterialNet, PaperNet, PaperWeightNet, SharedTrunkNet, StreamingNet
from .sensing import Belief, SensingCore

__all__ = [
    "Belief",
    "CheckpointMismatchError",
    "FeatureSettings",
    "PaperMaterialNet",
    "PaperNet",
    "PaperWeightNet",
    "SensingCore",
    "SharedTrunkNet",
    "StreamingNet",
    "fingerprint",
    "load_checkpoint",
    "mfcc",
    "save_checkpoint",
]
