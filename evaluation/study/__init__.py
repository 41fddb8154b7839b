"""Perceptual rating studies of gesture systems: export, simulated raters, import, analysis (docs/study.md)."""
