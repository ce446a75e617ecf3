"""One dataset format for simulated, imported and robot recordings."""

from .format import FORMAT_VERSION, GRAMS, MANIFEST_COLUMNS, ClipRow, DatasetError, Target, recorded_sim_version
from .reader import Dataset, Verified, open_dataset
from .writer import DatasetWriter

__all__ = ["FORMAT_VERSION", "GRAMS", "MANIFEST_COLUMNS", "ClipRow", "Dataset", "DatasetError", "DatasetWriter",
           "Target", "Verified", "open_dataset", "recorded_sim_version"]
