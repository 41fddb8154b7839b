"""GENEA-style numerical evaluation of gestures (algorithms.md §7) and the FGD motion autoencoder."""
