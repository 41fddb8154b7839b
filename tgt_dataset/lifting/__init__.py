"""2D-to-3D lifting: the Martinez et al. (2017) baseline trained on projected 3D motion (docs/lifting.md)."""
