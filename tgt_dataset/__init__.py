"""tgt: the TED Gesture-Type toolkit (dataset building, gesture libraries, lightweight generator)."""

__version__ = "0.1.0"
